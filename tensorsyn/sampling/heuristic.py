"""The opposition heuristic of thesis 5.1.1: a candidate object pose for a grasp posture.

Precision grasps hold the object between two opposition segments (thumb tip with index tip for
tripod, writing tripod, lateral tripod and tip pinch; thumb tip with the index middle segment for
palmar pinch and parallel extension: ``opposition`` of each grasp type in ``conf/hand/*.yaml``).
The object goes to the midpoint of the two segments' contact points and one of its three canonical
axes is aligned with the opposition axis; the free spin about that axis is drawn at random.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from tensorsyn.data import schema
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.rotations import axis_angle_quat, canonical, quat_between, quat_mul

CHAPTER5_TYPES = ("tripod", "palmar_pinch", "parallel_extension", "writing_tripod", "lateral_tripod", "tip_pinch")


def check_grasp_types(hand: HandSpec, types) -> list[str]:
    """The names as a list, or a ValueError naming the unknown ones and the hand's grasp types."""
    types = [str(t) for t in types]
    schema.check_labels(types, hand.grasp_type_names, f"grasp types of hand {hand.name!r} (conf/hand/{hand.name}.yaml)")
    return types


@dataclass
class Placement:
    position: torch.Tensor   # [B, 3] object centre, hand frame (m)
    rotation: torch.Tensor   # [B, 4] object orientation, hand frame (w >= 0)
    axis: torch.Tensor       # [B] canonical object axis aligned with the opposition axis
    opposition: torch.Tensor  # [B, 2, 3] the two opposition points


class OppositionHeuristic:
    """Batched: postures + grasp types -> object position and rotation in the hand frame."""

    def __init__(self, hand: HandSpec, kinematics: HandKinematics | None = None):
        self.hand = hand
        self.fk = kinematics or HandKinematics(hand)

    def opposition_points(self, posture: torch.Tensor, grasp_types: list[str]) -> torch.Tensor:
        """[B, 2, 3] positions of each grasp type's two opposition points (hand frame)."""
        check_grasp_types(self.hand, grasp_types)
        pts, _ = self.fk.points(self.hand.apply_coupling(posture.double()))
        names = self.fk.point_names
        ia = torch.tensor([names.index(self.hand.grasp_type_specs[t].opposition[0]) for t in grasp_types])
        ib = torch.tensor([names.index(self.hand.grasp_type_specs[t].opposition[1]) for t in grasp_types])
        rows = torch.arange(len(grasp_types))
        return torch.stack([pts[rows, ia], pts[rows, ib]], dim=1)

    def place(self, posture: torch.Tensor, grasp_types: list[str], generator: torch.Generator,
              axis: torch.Tensor | None = None) -> Placement:
        """Midpoint position; canonical ``axis`` (random if None) along the opposition, random spin."""
        opp = self.opposition_points(posture, grasp_types)
        B = len(grasp_types)
        d = opp[:, 1] - opp[:, 0]
        u = d / d.norm(dim=-1, keepdim=True).clamp(min=1e-9)
        if axis is None:
            axis = torch.randint(0, 3, (B,), generator=generator)
        e = torch.nn.functional.one_hot(axis, 3).double()
        align = quat_between(e, u)  # e . u = u_axis; flip e when negative so the arc is < 180 deg
        flip = quat_between(-e, u)
        align = torch.where(((e * u).sum(-1) < 0)[:, None], flip, align)
        spin = torch.rand(B, generator=generator, dtype=torch.float64) * 2 * math.pi
        rotation = canonical(quat_mul(axis_angle_quat(u, spin), align))
        return Placement(opp.mean(dim=1), rotation, axis, opp)
