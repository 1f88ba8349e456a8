"""The tactile grasp-size controller of thesis chapter 4 (equations 4.1-4.3, section 4.2.2).

The controlled variable is the *grasp size* (thumb-tip to index-tip distance, metres); the
synergy decoder turns it into a posture. Per 50 Hz sensor sample:

* signals: f_t = the tangential force of eq. 4.1, from the world-frame vector sum of the grasp
  type's fingertips' tangential components, T = sum_i R_i (f_x, f_y, 0)_i: a pinch carrying an
  object of weight W by friction has |T| = W, and squeeze friction that cancels between opposed
  fingertips reads nothing. ``tangential="sum"`` (thesis 4.3.2: "the sum of the x and y component
  forces measured in the fingertips"; the chapter's introduction: "the summation of the tangential
  contact forces") is f_t = |T|; ``tangential="mean"`` (the Figure 4.7 legend: "the average
  tangential force") is |T| / n over the n grasp fingertips, so G acts as G / n against the sum.
  f_n = the mean normal (z) force over the grasp's fingertips (the legend's "average normal force").
* filters (4.3.2): f'(n) = a f(n) + (1 - a) f'(n-1), a = ``alpha_tangential`` on f_t and on the
  world-frame vector the release test reads, a = ``alpha_normal`` on f_n.
* GRASP: f_des = G f_t + f_offset (4.1), thresholds f_low = f_des, f_high = f_des + w, and
  (4.2 as the text and Figure 4.3 describe it) g <- g - K [f_low - f_n]_+ + K [f_n - f_high]_+ :
  close while the force is below f_low, open while it is above f_high, hold in between.
  Eq. 4.2 as printed, g <- g + K (1[df_low>0] df_low - 1[df_high>0] df_high) with the thesis'
  df_low = f_low - f_n and df_high = f_high - f_n, never opens: df_high > 0 only while
  f_n < f_high, so when the force is too high (f_n > f_high) both indicator terms are zero, and
  when it is too low the grasp size grows (opens) by K df_low. The text ("the grasp size is
  reduced to apply greater force", "increase ... to apply less force") and Figure 4.3 fix the
  signs used here.
* RELEASE (4.2.2): entered once the angle between a world-frame force on the fingertips and
  gravity exceeds 90 degrees (strictly); then g <- g + K f_n (4.3). ``release_test="tangential"``
  (the thesis): the filtered net tangential force T, tested on every sample the caller enables
  (``controller.release_enabled``: the experiments gate it off while the hand closes and lifts).
  ``release_test="net"`` (a kept departure): the filtered net fingertip force, normal components
  included, whose direction is the load's even where tilted pads' tangential sum points up while
  the hand still carries the weight; armed only after ``arm_samples`` samples of a load along
  gravity above ``release_min_force`` (so squeezing an object that still rests on the table, or
  noise on an empty hand, cannot trigger it), and below that floor its direction is not trusted.
  There is no way back to GRASP.
* g is clamped to [g_min, g_max] after every update; an episode starts at g_max in GRASP.

A reading with NaN/inf (or the wrong number of fingertips) raises a ``ValueError`` naming the
fingertips, or with ``on_fault="hold"`` freezes the grasp size and state and sets ``fault``, so
the policy keeps sending the last good posture.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from tensorsyn.contracts import KeyContract, check_present, check_range, check_rotation_matrix

from tensorsyn.control.keys import (ARMED, F_HIGH, F_LOW, F_NORMAL, F_TANGENTIAL, F_WORLD, FAULT, FINGERTIP_FORCE,
                                    FINGERTIP_ROTATION, GRASP_SIZE, GRASP_STATE, LOAD_COUNT, RELEASE_ENABLED)

GRASP, RELEASE = 0, 1
FAULT_POLICIES = ("error", "hold")
TANGENTIAL = ("sum", "mean")
RELEASE_TESTS = ("tangential", "net")
MAX_FORCE = 100.0  # N: a fingertip reading above this is not newtons (mN, a sensor's raw counts)


class GraspSizeController(KeyContract, TensorDictModuleBase):
    """fingertip_force [*B, n_tips, 3] (+ fingertip_rotation [*B, n_tips, 3, 3]) -> grasp_size, grasp_state.

    ``fingertip_rotation`` maps each fingertip frame to the world; ``tips`` are the indices of the
    fingertips the grasp type uses (the others are ignored). Filter and arming state travel in
    the TensorDict (``controller`` sub-keys), so the module itself is stateless and batched:
    call :meth:`reset` for the initial TensorDict, then feed each output back with a new reading.
    Units: newtons, metres; ``K`` is metres of grasp size per newton per sample.
    """

    def __init__(self, *, n_tips: int, tips: Sequence[int], g_min: float, g_max: float, f_offset: float = 0.05,
                 gain: float = 2.0, K: float = 0.0008, width: float = 0.1, alpha_tangential: float = 0.7,
                 alpha_normal: float = 0.5, release: bool = True, release_min_force: float = 0.03, arm_samples: int = 10,
                 gravity: Sequence[float] = (0.0, 0.0, -9.81), on_fault: str = "error", tangential: str = "sum",
                 release_test: str = "tangential"):
        super().__init__()
        if tangential not in TANGENTIAL:
            raise ValueError(f"controller.tangential={tangential!r}: expected one of {TANGENTIAL}")
        if release_test not in RELEASE_TESTS:
            raise ValueError(f"controller.release_test={release_test!r}: expected one of {RELEASE_TESTS}")
        self.tangential, self.release_test = tangential, release_test
        tips = [int(t) for t in tips]
        if not tips or min(tips) < 0 or max(tips) >= n_tips:
            raise ValueError(f"controller.tips={tips}: need indices into the {n_tips} fingertips")
        if not 0.0 < alpha_tangential <= 1.0 or not 0.0 < alpha_normal <= 1.0:
            raise ValueError(f"controller alphas must lie in (0, 1]; got {alpha_tangential}, {alpha_normal}")
        if not g_min < g_max:
            raise ValueError(f"controller.g_min={g_min} must be below g_max={g_max}")
        if K <= 0 or width < 0 or f_offset < 0:
            raise ValueError(f"controller: K={K} must be positive, width={width} and f_offset={f_offset} non-negative")
        if on_fault not in FAULT_POLICIES:
            raise ValueError(f"controller.on_fault={on_fault!r}: expected one of {FAULT_POLICIES}")
        g = torch.as_tensor(gravity, dtype=torch.float64)
        if g.shape != (3,) or g.norm() == 0:
            raise ValueError(f"controller.gravity={list(gravity)}: need a non-zero 3-vector")
        self.n_tips, self.tips = int(n_tips), tips
        self.f_offset, self.gain, self.K, self.width = float(f_offset), float(gain), float(K), float(width)
        self.alpha_t, self.alpha_n = float(alpha_tangential), float(alpha_normal)
        self.g_min, self.g_max = float(g_min), float(g_max)
        if arm_samples < 1:
            raise ValueError(f"controller.arm_samples={arm_samples} must be at least 1")
        self.release, self.release_min_force, self.on_fault = bool(release), float(release_min_force), on_fault
        self.arm_samples = int(arm_samples)
        self.register_buffer("gravity_dir", g / g.norm())
        self._init_keys()

    @dataclass
    class _AcceptedKeys:
        fingertip_force: NestedKey = FINGERTIP_FORCE
        fingertip_rotation: NestedKey = FINGERTIP_ROTATION
        grasp_size: NestedKey = GRASP_SIZE
        grasp_state: NestedKey = GRASP_STATE
        f_t: NestedKey = F_TANGENTIAL
        f_n: NestedKey = F_NORMAL
        f_world: NestedKey = F_WORLD
        armed: NestedKey = ARMED
        load_count: NestedKey = LOAD_COUNT
        release_enabled: NestedKey = RELEASE_ENABLED
        f_low: NestedKey = F_LOW
        f_high: NestedKey = F_HIGH
        fault: NestedKey = FAULT

    def _keys_in_out(self):
        k = self.tensor_keys
        state = [k.grasp_size, k.grasp_state, k.f_t, k.f_n, k.f_world, k.armed, k.load_count]
        return ([k.fingertip_force, k.fingertip_rotation, *state, *([k.release_enabled] if self.release else [])],
                [*state, k.f_low, k.f_high, k.fault])

    def set_limits(self, g_min: float, g_max: float) -> None:
        """New clamp bounds (m), e.g. per object: g_max is where an episode starts."""
        if not g_min < g_max:
            raise ValueError(f"controller.g_min={g_min} must be below g_max={g_max}")
        self.g_min, self.g_max = float(g_min), float(g_max)

    def reset(self, batch_size: Sequence[int] = (), grasp_size: float | None = None) -> TensorDict:
        """Initial state: GRASP at ``grasp_size`` (default g_max), filters at zero, release not armed."""
        b, k = tuple(batch_size), self.tensor_keys
        g = self.g_max if grasp_size is None else float(grasp_size)
        return TensorDict({
            k.grasp_size: torch.full(b, min(max(g, self.g_min), self.g_max), dtype=torch.float64),
            k.grasp_state: torch.full(b, GRASP, dtype=torch.int64),
            k.f_t: torch.zeros(b, dtype=torch.float64), k.f_n: torch.zeros(b, dtype=torch.float64),
            k.f_world: torch.zeros(*b, 3, dtype=torch.float64), k.armed: torch.zeros(b, dtype=torch.bool),
            k.load_count: torch.zeros(b, dtype=torch.int64), k.release_enabled: torch.ones(b, dtype=torch.bool),
            k.f_low: torch.zeros(b, dtype=torch.float64), k.f_high: torch.zeros(b, dtype=torch.float64),
            k.fault: torch.zeros(b, dtype=torch.bool),
        }, batch_size=b)

    def _reading(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(forces, rotations, per-row finite mask), after the presence, shape, unit and rotation checks."""
        k = self.tensor_keys
        check_present(td, self.in_keys, "GraspSizeController")
        f = td.get(k.fingertip_force).to(torch.float64)
        r = td.get(k.fingertip_rotation).to(torch.float64)
        batch = tuple(td.batch_size)
        if f.shape != (*batch, self.n_tips, 3):
            raise ValueError(f"{k.fingertip_force} has shape {list(f.shape)}; expected {[*batch, self.n_tips, 3]} "
                             f"(a fingertip is missing or extra)")
        if r.shape != (*batch, self.n_tips, 3, 3):
            raise ValueError(f"{k.fingertip_rotation} has shape {list(r.shape)}; expected {[*batch, self.n_tips, 3, 3]}")
        used = f[..., self.tips, :]
        check_range(td, k.fingertip_force, 0.0, MAX_FORCE, "N", "GraspSizeController", value=used.norm(dim=-1),
                    what="magnitudes at the grasp's fingertips",
                    hint="forces are in newtons, not mN; no fingertip of a hand presses that hard")
        check_rotation_matrix(td, k.fingertip_rotation, "GraspSizeController", value=r[..., self.tips, :, :])
        finite = torch.isfinite(used).all(-1).all(-1) & torch.isfinite(r[..., self.tips, :, :]).flatten(-3).all(-1)
        if not bool(finite.all()) and self.on_fault == "error":
            bad = sorted({self.tips[i] for i in torch.nonzero(~torch.isfinite(used).all(-1))[:, -1].tolist()})
            raise ValueError(f"{k.fingertip_force}: non-finite reading at fingertip indices {bad or 'rotation'}; "
                             f"set controller.on_fault=hold to hold the last posture instead")
        return torch.nan_to_num(f), torch.nan_to_num(r), finite

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        k = self.tensor_keys
        f, rot, finite = self._reading(td)
        f, rot = f[..., self.tips, :], rot[..., self.tips, :, :]
        tangential = f.clone()
        tangential[..., 2] = 0.0
        t_world = (rot @ tangential.unsqueeze(-1)).squeeze(-1).sum(-2)  # net tangential force T, world
        f_t_raw = t_world.norm(dim=-1) / (len(self.tips) if self.tangential == "mean" else 1)
        if self.release_test == "tangential":
            f_world_raw = t_world
        else:  # the net fingertip force, normal components included
            f_world_raw = (rot @ f.unsqueeze(-1)).squeeze(-1).sum(-2)
        f_n_raw = f[..., 2].mean(-1)

        f_t = self.alpha_t * f_t_raw + (1 - self.alpha_t) * td.get(k.f_t)
        f_n = self.alpha_n * f_n_raw + (1 - self.alpha_n) * td.get(k.f_n)
        f_world = self.alpha_t * f_world_raw + (1 - self.alpha_t) * td.get(k.f_world)

        f_low = self.gain * f_t + self.f_offset                        # eq. 4.1
        f_high = f_low + self.width
        dg_grasp = -self.K * (f_low - f_n).clamp_min(0) + self.K * (f_n - f_high).clamp_min(0)  # eq. 4.2
        dg_release = self.K * f_n                                        # eq. 4.3

        state = td.get(k.grasp_state)
        armed, count = td.get(k.armed), td.get(k.load_count)
        if self.release:
            magnitude = f_world.norm(dim=-1)
            cos = (f_world @ self.gravity_dir) / magnitude.clamp_min(1e-12)
            enabled = td.get(k.release_enabled)
            if self.release_test == "tangential":
                upward = enabled & (magnitude > 0) & (cos < 0)            # angle > 90 degrees, strictly
            else:
                loaded = (magnitude > self.release_min_force) & enabled
                count = torch.where(loaded & (cos > 0), count + 1, torch.zeros_like(count))
                armed = armed | (count >= self.arm_samples)
                upward = loaded & (cos < 0) & armed
            state = torch.where((state == GRASP) & upward, torch.full_like(state, RELEASE), state)
        g_old = td.get(k.grasp_size)
        g = g_old + torch.where(state == RELEASE, dg_release, dg_grasp)
        g = g.clamp(self.g_min, self.g_max)

        keep = ~finite  # a faulty reading freezes everything
        out = {k.grasp_size: torch.where(keep, g_old, g), k.grasp_state: torch.where(keep, td.get(k.grasp_state), state),
               k.f_t: torch.where(keep, td.get(k.f_t), f_t), k.f_n: torch.where(keep, td.get(k.f_n), f_n),
               k.f_world: torch.where(keep.unsqueeze(-1), td.get(k.f_world), f_world),
               k.armed: torch.where(keep, td.get(k.armed), armed), k.load_count: torch.where(keep, td.get(k.load_count), count), k.f_low: f_low, k.f_high: f_high, k.fault: keep}
        for key, value in out.items():
            td.set(key, value)
        return td


def angle_to_gravity(f_world: torch.Tensor, gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> torch.Tensor:
    """Angle (degrees) between force vectors [..., 3] and gravity, for logs and plots."""
    g = torch.as_tensor(gravity, dtype=f_world.dtype)
    cos = (f_world @ g) / (f_world.norm(dim=-1) * g.norm()).clamp_min(1e-12)
    return torch.rad2deg(torch.arccos(cos.clamp(-1.0, 1.0)))


__all__ = ["GRASP", "RELEASE", "RELEASE_TESTS", "TANGENTIAL", "GraspSizeController", "angle_to_gravity"]
