"""Grasp-size controller + conditional synergy decoder: force reading in, posture out (thesis Fig. 4.4).

The decoder is a cVAE conditioned on ``grasp_type`` and ``grasp_size``. **Each row of the batch (an
episode) keeps one latent point** from :meth:`SynergyForcePolicy.reset` for the whole grasp: a
prior N(0, I) sample (:meth:`~SynergyForcePolicy.sample_prior`, thesis 4.2.3) or a dataset
posterior mean (:meth:`~SynergyForcePolicy.encode`). Only the grasp size (from the controller) and
the grasp type change the decoded posture, so the hand closes and opens along one
synergy-consistent family of postures.

``controller=None`` is the open-loop baseline: the grasp size is whatever the caller wrote into
the TensorDict (e.g. a fixed dataset value), and no force is read.

``aperture=True``: the grasp size the controller commands is the decoded posture's fingertip
aperture (``HandKinematics.grasp_size``, metres), not the raw condition value, so eqs 4.2-4.3's
metres are metres at the fingertips whatever the decoder's own scale (a cVAE fed the grasp size in
raw metres moved the pads 0.1-0.2 mm per mm of condition; z-scored, ``standardize_condition``,
0.95 as the data do). At ``reset`` each row's decoded family is tabulated over condition values
(``condition_range``; None: the grasp type's training grasp sizes, so the decoder is not asked to
extrapolate) as the row's running maximum, so the map is monotone, and ``decode`` inverts that
table per row.

A posture that is not finite is never returned: with ``on_fault="hold"`` the row's last good
posture is repeated (and ``controller.fault`` set), otherwise a ``ValueError`` is raised.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.contracts import KeyContract, check_present, check_range, check_width, make_accepted_keys

from tensorsyn.control.grasp_size import FAULT_POLICIES, GraspSizeController
from tensorsyn.control.keys import APERTURE_TABLE, FAULT, GRASP_SIZE, GRASP_TYPE, POSTURE
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.synergy.keys import CONDITION, SYNERGY_Z

REQUIRED_CONDITION = (GRASP_TYPE, GRASP_SIZE)
MAX_GRASP_SIZE = 0.5  # m: no hand's fingertips open half a metre; a grasp size above it is in cm or mm


def interp(x: torch.Tensor, xp: torch.Tensor, fp: torch.Tensor) -> torch.Tensor:
    """Row-wise ``numpy.interp``: x [B], xp [B, N] non-decreasing, fp [N] -> [B] (clamped at the ends)."""
    n = xp.shape[-1]
    j = (torch.searchsorted(xp.contiguous(), x.unsqueeze(-1).contiguous(), right=True).squeeze(-1) - 1).clamp(0, n - 2)
    x0, x1 = xp.gather(-1, j.unsqueeze(-1)).squeeze(-1), xp.gather(-1, (j + 1).unsqueeze(-1)).squeeze(-1)
    f0, f1 = fp[j], fp[j + 1]
    rise = x1 - x0
    out = f0 + torch.where(rise > 0, (f1 - f0) / torch.where(rise > 0, rise, torch.ones_like(rise)), torch.zeros_like(rise)) * (x - x0)
    return torch.where(x <= xp[..., 0], fp[0], torch.where(x >= xp[..., -1], fp[-1], out))


def trained_grasp_sizes(model, grasp_type: torch.Tensor) -> tuple[float, float]:
    """(smallest, largest) grasp-size condition among the model's training conditions of the grasp
    type ``grasp_type`` (a one-hot): the range its decoder was fitted on."""
    slices = model.condition_slices
    values = model.condition_values
    rows = (values[:, slices[GRASP_TYPE]] == grasp_type).all(-1)
    if not bool(rows.any()):
        raise ValueError(f"the synergy model saw no training grasp of this grasp type (one-hot {grasp_type.tolist()}): "
                         f"give force_policy.condition_range")
    sizes = values[rows, slices[GRASP_SIZE]].flatten()
    return float(sizes.min()), float(sizes.max())


class SynergyForcePolicy(KeyContract, TensorDictModuleBase):
    """(fingertip_force, fingertip_rotation, controller state) [B] -> grasp_size, grasp_state, posture [B].

    Built by Hydra as a partial (``conf/force.yaml`` ``policy``): the driver completes it with
    the trained ``model``, the episode's ``controller`` (None: open loop), ``grasp_type``, the
    dataset's ``grasp_types`` vocabulary and the ``hand`` (its fingertip kinematics, for ``aperture``).
    Keys: the controller's, plus ``synergy_z``, ``posture`` (the last one is read), ``aperture`` (the
    table :meth:`reset` writes), ``fault`` and ``grasp_type`` (written by :meth:`reset`); ``set_keys``
    remaps them, the controller's through the controller.
    """

    def __init__(self, model, controller: GraspSizeController | None, grasp_type: str, grasp_types: Sequence[str], *,
                 hand: HandSpec | None = None, on_fault: str = "error", aperture: bool = True, condition_range: Sequence[float] | None = None,
                 condition_points: int = 76):
        super().__init__()
        missing = [k for k in REQUIRED_CONDITION if k not in model.condition_keys]
        if missing:
            raise ValueError(f"the synergy model is conditioned on {model.condition_keys}; the force controller "
                             f"needs {list(REQUIRED_CONDITION)} (train with model.condition_keys=[grasp_type,grasp_size])")
        grasp_types = list(grasp_types)
        if grasp_type not in grasp_types:
            raise ValueError(f"grasp_type={grasp_type!r} not in {grasp_types}")
        if on_fault not in FAULT_POLICIES:
            raise ValueError(f"on_fault={on_fault!r}: expected one of {FAULT_POLICIES}")
        self.model, self.controller, self.on_fault = model, controller, on_fault
        if aperture and hand is None:
            raise ValueError("SynergyForcePolicy(aperture=True) needs the hand (HandSpec) for its fingertip kinematics")
        self._kinematics = HandKinematics(hand) if aperture else None
        self.grasp_type_name = grasp_type
        self.grasp_type = torch.nn.functional.one_hot(torch.tensor(grasp_types.index(grasp_type)), len(grasp_types)).float()
        if condition_range is None:
            condition_range = trained_grasp_sizes(model, self.grasp_type)
        self.conditions = torch.linspace(float(condition_range[0]), float(condition_range[1]), int(condition_points))
        self.conditioner = model.conditioner
        self.decoder = model.decoder
        # the controller's keys (remapped through it) and the policy's own; reset also writes grasp_type
        own = {"grasp_size": GRASP_SIZE, "grasp_type": GRASP_TYPE, "synergy_z": SYNERGY_Z, "posture": POSTURE,
               "aperture": APERTURE_TABLE, "fault": FAULT}
        controller_keys = dataclasses.asdict(controller.tensor_keys) if controller is not None else {}
        self._init_keys(make_accepted_keys({**controller_keys, **{k: v for k, v in own.items() if k not in controller_keys}}))

    def _keys_in_out(self):
        k = self.tensor_keys
        own = [k.synergy_z, k.posture, *([k.aperture] if self.aperture else [])]
        if not self.feedback:
            return [k.grasp_size, *own], [k.posture, k.fault]
        return [*self.controller.in_keys, *own], [*self.controller.out_keys, k.posture]

    def _on_set_keys(self, remap: dict) -> None:
        if self.feedback:
            self.controller.set_keys(**{n: key for n, key in remap.items() if n in self.controller.accepted_keys()})

    @property
    def feedback(self) -> bool:
        return self.controller is not None

    @property
    def aperture(self) -> bool:
        return self._kinematics is not None

    def sample_prior(self, batch: int, generator: torch.Generator) -> torch.Tensor:
        """[batch, latent_dim] latent points from the cVAE prior N(0, I)."""
        return torch.randn(batch, self.model.latent_dim, generator=generator)

    def encode(self, posture: torch.Tensor, grasp_size: torch.Tensor) -> torch.Tensor:
        """[B, latent_dim] posterior means of ``posture`` [B, n_joints] at this grasp type and ``grasp_size`` [B]."""
        batch = TensorDict({GRASP_SIZE: grasp_size.to(torch.float32), POSTURE: posture.float(),
                            GRASP_TYPE: self.grasp_type.expand(len(posture), -1)}, [len(posture)])
        with torch.no_grad():
            return self.model.encode(batch.get(POSTURE), self.conditioner(batch).get(CONDITION))[0]

    def reset(self, z: torch.Tensor, grasp_size: torch.Tensor) -> TensorDict:
        """Start of GRASP for ``z`` [B, latent_dim] at ``grasp_size`` [B] (clamped to the controller's
        bounds): controller state, latent points, aperture tables and the first postures."""
        b, k = len(z), self.tensor_keys
        grasp_size = torch.as_tensor(grasp_size, dtype=torch.float64).expand(b)
        if self.feedback:
            td = self.controller.reset((b,))
            td.set(k.grasp_size, grasp_size.clamp(self.controller.g_min, self.controller.g_max))
        else:
            td = TensorDict({k.grasp_size: grasp_size.clone()}, [b])
        td.set(k.synergy_z, z.float())
        td.set(k.grasp_type, self.grasp_type.expand(b, -1))
        td.set(k.posture, torch.full((b, self.model.hand.n_joints), float("nan")))
        if self.aperture:
            fk = self._kinematics.grasp_size(self.postures(td, self.conditions.expand(b, -1)).flatten(0, 1).double())
            table = torch.cummax(fk.reshape(b, -1), -1).values
            span = table[:, -1] - table[:, 0]
            if bool((span < 1e-3).any()):
                raise ValueError(f"the cVAE's decoded {self.grasp_type_name!r} family spans under 1 mm of fingertip "
                                 f"aperture over grasp_size condition {self.conditions[0].item():.3f}-"
                                 f"{self.conditions[-1].item():.3f} (rows {torch.nonzero(span < 1e-3).flatten().tolist()}): "
                                 f"it ignores its grasp-size condition (train longer, or aperture=false)")
            td.set(k.aperture, table)
        return self.decode(td, first=True)

    def aperture_range(self, td: TensorDictBase) -> torch.Tensor:
        """[B, 2] (smallest, largest) fingertip aperture (m) each row's posture family reaches."""
        table = td.get(self.tensor_keys.aperture)
        return torch.stack([table[:, 0], table[:, -1]], -1)

    def condition(self, td: TensorDictBase, sizes: torch.Tensor) -> torch.Tensor:
        """The cVAE grasp-size condition for commanded grasp sizes [B, n] (the identity unless ``aperture``)."""
        if not self.aperture:
            return sizes
        table = td.get(self.tensor_keys.aperture)
        cond = self.conditions.double()
        cols = [interp(sizes[:, k].double(), table, cond) for k in range(sizes.shape[1])]
        return torch.stack(cols, -1).to(sizes.dtype)

    def decode(self, td: TensorDictBase, first: bool = False) -> TensorDictBase:
        """Postures [B, n_joints] for the TensorDict's grasp sizes and grasp type, at the rows' latent points
        (``fault`` marks the rows that repeat their last posture)."""
        k = self.tensor_keys
        check_present(td, [key for key in self.in_keys if key not in self._controller_in_keys()], "SynergyForcePolicy")
        last = check_width(td, k.posture, self.model.hand.n_joints, "the last posture, radians", "SynergyForcePolicy")
        sizes = td.get(k.grasp_size)
        check_range(td, k.grasp_size, -MAX_GRASP_SIZE, MAX_GRASP_SIZE, "m", "SynergyForcePolicy",
                    hint="grasp sizes are fingertip distances in metres, not cm or mm")
        posture = self.postures(td, self.condition(td, sizes.unsqueeze(-1)))[:, 0]
        bad = ~torch.isfinite(posture).all(-1)
        if bool(bad.any()):
            if self.on_fault == "error" or first:
                raise ValueError(f"the decoder returned a non-finite posture at grasp_size={sizes[bad].tolist()}")
            posture = torch.where(bad.unsqueeze(-1), last, posture)
        td.set(k.fault, bad | td.get(k.fault, torch.zeros_like(bad)))
        td.set(k.posture, posture)
        return td

    def _controller_in_keys(self) -> list:
        """The controller's own inputs (its forward checks them); the policy checks the rest."""
        return list(self.controller.in_keys) if self.feedback else []

    def postures(self, td: TensorDictBase, conditions: torch.Tensor) -> torch.Tensor:
        """Postures [B, n, n_joints] at grasp-size condition values ``conditions`` [B, n], with each row's
        latent point and the grasp type."""
        b, n = conditions.shape
        z = check_width(td, self.tensor_keys.synergy_z, self.model.latent_dim, "latent point", "SynergyForcePolicy")
        batch = TensorDict({GRASP_SIZE: conditions.reshape(-1).to(torch.float32),
                            GRASP_TYPE: self.grasp_type.expand(b * n, -1),
                            SYNERGY_Z: z.repeat_interleave(n, 0)}, [b * n])
        with torch.no_grad():
            return self.decoder(self.conditioner(batch)).get(POSTURE).reshape(b, n, -1)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        if not self.feedback:
            return self.decode(td)
        k = self.tensor_keys
        check_present(td, self.in_keys, "SynergyForcePolicy")
        last = td.get(k.posture)
        self.controller(td)
        fault = td.get(k.fault)
        td = self.decode(td)
        if bool(fault.any()):  # nothing trustworthy to decode from: hold the row's last posture
            td.set(k.posture, torch.where(fault.unsqueeze(-1), last, td.get(k.posture)))
        return td
