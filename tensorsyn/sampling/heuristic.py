"""The opposition heuristic of thesis 5.1.1: a candidate object pose for a grasp posture.

Precision grasps hold the object between two opposition segments (thumb tip with index tip for
tripod, writing tripod, lateral tripod and tip pinch; thumb tip with the index middle segment for
palmar pinch and parallel extension: ``opposition`` of each grasp type in ``conf/hand/*.yaml``).
The object goes to the midpoint of the two segments' contact points and one of its three canonical
axes is aligned with the opposition axis. The thesis leaves the spin about that axis open:
``spin: random`` (default) draws it uniformly; ``spin: palm`` (a variant) turns the object so that
the one of its two other canonical axes (either sign) closest to the hand's outward palm normal
(``HandSpec.palm_normal``) points along the normal's part perpendicular to the opposition axis, a
deterministic rule that makes the rotation a function of the posture and the side.

The posture a prior samples has its own opening, unrelated to the object: placed at that posture's
midpoint, an object wider than the opening starts inside the fingers and one narrower is never
squeezed (tests/benchmarks/heuristic_diagnosis.py measured this as the main failure: tripod postures
close to 4.1 cm on objects of median width 4.0 cm and held 11%; tip pinch closes to 1.4 cm and held
74%). So the heuristic works along the posture's closing path, the joint angles scaled by ``lam``
(the executor's open start is the same path at ``1 - open_fraction``): the object's faces go where
the opposition points meet the side (opening = side width ``w``, the midpoint there), and the
commanded posture closes on to an opening of ``w - squeeze``, "closing the fingers until they firmly
grasp the object" (thesis 5.1; ``squeeze`` = 0.5 cm, the thesis' test-time g_s = s - 0.5 cm). A side
fits when its width lies on the path's first closing stretch (until the opposition points pass
each other) with the open start at least ``clearance`` wider; the aligned axis is drawn among the
sides that fit.

The opening is measured between two points only, so the rest of a digit can still lie inside the
object at the open start (palmar pinch opposes the thumb *tip* to the index *middle* segment, an
axis not normal to the thumb's pad: 39% of its placements started more than 2 mm inside the object
with the thumb's distal or middle segment). The generation therefore also checks each placement for
collision in the physics scene (:meth:`~tensorsyn.sampling.execution.GraspExecutor.start_overlap`)
and redraws those overlapping by more than ``max_overlap``
(:func:`~tensorsyn.sampling.generation.heuristic_candidates`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from tensorsyn.data import schema
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.objects import ObjectSpec
from tensorsyn.rotations import axis_angle_quat, canonical, quat_between, quat_mul, quat_rotate

SPINS = ("random", "palm")
CHAPTER5_TYPES = ("tripod", "palmar_pinch", "parallel_extension", "writing_tripod", "lateral_tripod", "tip_pinch")


def check_grasp_types(hand: HandSpec, types) -> list[str]:
    """The names as a list, or a ValueError naming the unknown ones and the hand's grasp types."""
    types = [str(t) for t in types]
    schema.check_labels(types, hand.grasp_type_names, f"grasp types of hand {hand.name!r} (conf/hand/{hand.name}.yaml)")
    return types


@dataclass
class HeuristicConfig:
    squeeze: float = 0.005         # m, commanded opening = side width - squeeze
    clearance: float = 0.005       # m, the open start must be at least this much wider than the side
    max_draws: int = 10            # prior batches drawn per shard to find postures that fit the object
    path: tuple[float, float] = (0.3, 1.6)  # range of the closing-path scale lam searched
    path_points: int = 66
    max_overlap: float = 0.002     # m, deepest hand-object overlap allowed at the open start (placement check)
    spin: str = "random"           # spin about the aligned axis: random (uniform) | palm (see the module doc)

    def __post_init__(self) -> None:
        self.path = tuple(float(x) for x in self.path)
        if not (self.squeeze >= 0 and self.clearance >= 0 and self.max_draws >= 1
                and 0 < self.path[0] < self.path[1] and self.path_points >= 3 and self.max_overlap >= 0):
            raise ValueError(f"heuristic: need squeeze >= 0, clearance >= 0, max_draws >= 1, "
                             f"0 < path[0] < path[1], path_points >= 3, max_overlap >= 0; got {self}")
        if self.spin not in SPINS:
            raise ValueError(f"heuristic.spin={self.spin!r}: expected one of {SPINS}")


@dataclass
class Placement:
    position: torch.Tensor   # [B, 3] object centre, hand frame (m)
    rotation: torch.Tensor   # [B, 4] object orientation, hand frame (w >= 0)
    axis: torch.Tensor       # [B] canonical object axis aligned with the opposition axis
    opposition: torch.Tensor  # [B, 2, 3] the two opposition points where they meet the object's faces
    posture: torch.Tensor    # [B, n_joints] commanded posture (the sampled one, closed on to w - squeeze)
    fits: torch.Tensor       # [B] bool: the aligned side fits the posture's closing path


class OppositionHeuristic:
    """Batched: postures + grasp types -> object position and rotation in the hand frame."""

    def __init__(self, hand: HandSpec, config: HeuristicConfig | None = None, *, open_fraction: float,
                 kinematics: HandKinematics | None = None):
        """``open_fraction``: the executor's (``ExecutionConfig.open_fraction``): its fingers start at
        ``(1 - open_fraction)`` times the commanded posture."""
        if not 0 <= open_fraction < 1:
            raise ValueError(f"OppositionHeuristic: open_fraction must be in [0, 1), got {open_fraction}")
        self.hand, self.cfg, self.open_fraction = hand, config or HeuristicConfig(), float(open_fraction)
        self.fk = kinematics or HandKinematics(hand)
        self.limits = joint_limits(hand).double()

    def opposition_points(self, posture: torch.Tensor, grasp_types: list[str]) -> torch.Tensor:
        """[B, 2, 3] positions of each grasp type's two opposition points (hand frame)."""
        check_grasp_types(self.hand, grasp_types)
        pts, _ = self.fk.points(self.hand.apply_coupling(posture.double()))
        names = self.fk.point_names
        ia = torch.tensor([names.index(self.hand.grasp_type_specs[t].opposition[0]) for t in grasp_types])
        ib = torch.tensor([names.index(self.hand.grasp_type_specs[t].opposition[1]) for t in grasp_types])
        rows = torch.arange(len(grasp_types))
        return torch.stack([pts[rows, ia], pts[rows, ib]], dim=1)

    def along_path(self, posture: torch.Tensor, lam: torch.Tensor) -> torch.Tensor:
        """Postures [..., n_joints] on the closing path: ``lam * posture`` within the joint limits."""
        q = lam[..., None] * posture.double()
        return torch.maximum(torch.minimum(q, self.limits[:, 1]), self.limits[:, 0])

    def opening(self, posture: torch.Tensor, grasp_types: list[str], lam: torch.Tensor) -> torch.Tensor:
        """[B, L] opposition distance along the closing path at the scales ``lam`` [L]."""
        B, L = len(grasp_types), len(lam)
        q = self.along_path(posture[:, None, :], lam[None, :].expand(B, L)).reshape(B * L, -1)
        opp = self.opposition_points(q, [t for t in grasp_types for _ in range(L)])
        return (opp[:, 1] - opp[:, 0]).norm(dim=-1).reshape(B, L)

    def place(self, posture: torch.Tensor, grasp_types: list[str], objects: list[ObjectSpec],
              generator: torch.Generator, axis: torch.Tensor | None = None) -> Placement:
        """Faces at the opposition points on the closing path, one canonical axis along the opposition
        (drawn among the sides that fit unless ``axis`` is given), random spin; the commanded posture
        closes ``squeeze`` further. A posture no side fits gets its closest side (``fits`` False)."""
        check_grasp_types(self.hand, grasp_types)
        B, cfg, posture = len(grasp_types), self.cfg, posture.double()
        if len(objects) != B or posture.shape[0] != B:
            raise ValueError(f"place: {posture.shape[0]} postures, {len(grasp_types)} grasp types and "
                             f"{len(objects)} objects must be as many")
        lam = torch.linspace(*cfg.path, cfg.path_points, dtype=torch.float64)
        A = self.opening(posture, grasp_types, lam)                          # [B, L]
        # the first closing stretch: up to where the opening stops shrinking (the points pass each other)
        rising = torch.cat([A[:, 1:] > A[:, :-1], torch.ones(B, 1, dtype=torch.bool)], dim=1)
        end = rising.long().argmax(dim=1)                                     # last index of the stretch
        widths = torch.tensor([[o.width(k) for k in range(3)] for o in objects], dtype=torch.float64)  # [B, 3]
        idx = torch.arange(cfg.path_points)
        stretch = idx[None, :] <= end[:, None]
        Amin = A.gather(1, end[:, None])                                      # [B, 1]
        # lam where the opening (monotone on the stretch) reaches each width: interpolate on the grid
        def lam_at(target):                                                   # target [B, K] -> lam [B, K]
            Ad = torch.where(stretch, A, torch.full_like(A, -1.0))            # decreasing on the stretch
            j = (Ad[:, None, :] > target[..., None]).sum(-1).clamp(1, cfg.path_points - 1)  # first index below
            j = torch.minimum(j, end[:, None].clamp(min=1))
            a0, a1 = A.gather(1, j - 1), A.gather(1, j)
            t = ((a0 - target) / (a0 - a1).clamp(min=1e-12)).clamp(0, 1)
            return lam[j - 1] + t * (lam[j] - lam[j - 1])
        lam_contact, lam_squeeze = lam_at(widths), lam_at(widths - cfg.squeeze)
        start = (1 - self.open_fraction) * lam_squeeze                          # the executor's open start
        opp_start = self.opposition_points(self.along_path(posture.repeat_interleave(3, 0), start.reshape(-1)),
                                           [t for t in grasp_types for _ in range(3)])
        A_start = (opp_start[:, 1] - opp_start[:, 0]).norm(dim=-1).reshape(B, 3)
        fits = ((widths - cfg.squeeze) >= Amin) & (A_start >= widths + cfg.clearance) & (start >= cfg.path[0])
        if axis is None:
            weight = torch.where(fits, 1.0, 0.0)
            slack = torch.minimum(widths - cfg.squeeze - Amin, A_start - widths - cfg.clearance)
            fallback = torch.nn.functional.one_hot(slack.argmax(dim=1), 3).double()
            weight = torch.where(fits.any(1, keepdim=True), weight, fallback)
            axis = torch.multinomial(weight, 1, generator=generator)[:, 0] if B else torch.zeros(0, dtype=torch.long)
        axis = axis.long()
        rows = torch.arange(B)
        contact = self.along_path(posture, lam_contact[rows, axis])
        opp = self.opposition_points(contact, grasp_types)
        d = opp[:, 1] - opp[:, 0]
        u = d / d.norm(dim=-1, keepdim=True).clamp(min=1e-9)
        e = torch.nn.functional.one_hot(axis, 3).double()
        align = quat_between(e, u)  # e . u = u_axis; flip e when negative so the arc is < 180 deg
        flip = quat_between(-e, u)
        align = torch.where(((e * u).sum(-1) < 0)[:, None], flip, align)
        if cfg.spin == "palm":
            spin = self.palm_spin(align, axis, u)
        else:
            spin = torch.rand(B, generator=generator, dtype=torch.float64) * 2 * math.pi
        rotation = canonical(quat_mul(axis_angle_quat(u, spin), align))
        command = self.along_path(posture, lam_squeeze[rows, axis])
        return Placement(opp.mean(dim=1), rotation, axis, opp, command, fits[rows, axis])

    def palm_spin(self, align: torch.Tensor, axis: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """[B] spin (rad) about ``u`` after ``align`` that turns the closest of the object's two other
        canonical axes (either sign) onto the palm normal's part perpendicular to ``u``."""
        normal = torch.tensor(self.hand.palm_normal, dtype=torch.float64).expand_as(u)
        target = normal - (normal * u).sum(-1, keepdim=True) * u
        target = target / target.norm(dim=-1, keepdim=True).clamp(min=1e-9)  # (normal along u: spin 0 below)
        others = torch.stack([(axis + 1) % 3, (axis + 2) % 3], dim=1)                      # [B, 2]
        e = torch.nn.functional.one_hot(others, 3).double()                              # [B, 2, 3]
        cand = quat_rotate(align[:, None, :].expand(-1, 2, -1), e)                       # [B, 2, 3], perpendicular to u
        cand = torch.cat([cand, -cand], dim=1)                                           # either sign
        best = (cand * target[:, None, :]).sum(-1).argmax(dim=1)
        a = cand[torch.arange(len(u)), best]
        return torch.atan2((torch.linalg.cross(a, target, dim=-1) * u).sum(-1), (a * target).sum(-1))
