"""The recorded grasp a force experiment starts from: the dataset grasp nearest to a prop.

The experiments need a grasp pose that is known to hold in MuJoCo, so each prop borrows the
verified dataset grasp of the requested type on an object of the same shape and graspable side
whose width is closest to the prop's; its object pose in the hand frame places the wrist, its
grasp size is the open-loop baseline's fixed grasp size, and the cVAE's posterior mean for it is
the latent point of the ``dataset`` latent mode. A box prop may borrow a grasp on another side of
a dataset box: ``rotation`` then includes the turn taking the prop's side axis onto that side's.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase

from tensorsyn.data import schema
from tensorsyn.objects import ObjectSpec
from tensorsyn.rotations import quat_mul


@dataclass
class RecordedGrasp:
    index: int                 # row in the dataset
    posture: torch.Tensor      # [n_joints] commanded posture
    grasp_size: float          # m, of the commanded posture
    tip_distance: float        # m, fingertip distance measured while holding (object_grasp_size)
    position: torch.Tensor     # [3] object centre in the hand frame
    rotation: torch.Tensor     # [4] object orientation in the hand frame (w, x, y, z)
    side_size: float           # m


def recorded_grasp(td: TensorDictBase, manifest: dict, grasp_type: str, obj: ObjectSpec) -> RecordedGrasp:
    """The verified ``grasp_type`` grasp on a same-shape, same-side object nearest in width to ``obj``."""
    needed = (schema.GRASP_TYPE, schema.SIDE_SIZE, schema.GRASP_SIZE, schema.OBJECT_GRASP_SIZE, schema.POSITION,
              schema.ROTATION, schema.OBJECT_ID, schema.SIDE_ID)
    missing = [k for k in needed if k not in td.keys()]
    if missing:
        raise ValueError(f"the dataset lacks {missing}: the force experiments need recorded object poses")
    objects = manifest["objects"]
    wanted = schema.one_hot([grasp_type], manifest["grasp_types"], f"the dataset's grasp types (hand {manifest['hand']!r})")
    rows = (td.get(schema.GRASP_TYPE) == wanted).all(-1)
    if schema.VERIFIED in td.keys():
        rows &= td.get(schema.VERIFIED)
    side = obj.sides[0]
    names = [objects[o]["sides"][s] for o, s in zip(td.get(schema.OBJECT_ID).tolist(), td.get(schema.SIDE_ID).tolist())]
    same = torch.tensor([objects[o]["shape"] == obj.shape and (obj.shape == "box" or n == side)
                         for o, n in zip(td.get(schema.OBJECT_ID).tolist(), names)])
    candidates = torch.nonzero(rows & same).flatten()
    if len(candidates) == 0:
        raise ValueError(f"the dataset has no verified {grasp_type!r} grasp of a {obj.shape} by its {side!r} side "
                         f"(prop {obj.name!r})")
    gap = (td.get(schema.SIDE_SIZE)[candidates].double() - obj.side_width(side)).abs()
    i = int(candidates[int(gap.argmin())])
    row = td[i]
    rotation = row[schema.ROTATION].double()
    if obj.shape == "box" and names[i] != side:
        rotation = quat_mul(rotation, _AXIS_TURNS[(side, names[i])])
    return RecordedGrasp(index=i, posture=row[schema.POSTURE].double(), grasp_size=float(row[schema.GRASP_SIZE]),
                         tip_distance=float(row[schema.OBJECT_GRASP_SIZE]), position=row[schema.POSITION].double(),
                         rotation=rotation, side_size=float(row[schema.SIDE_SIZE]))


_H = 0.5 ** 0.5
# (prop side, dataset side) -> quaternion turning the prop's side axis onto the dataset side's axis
_AXIS_TURNS = {(a, b): torch.tensor(q, dtype=torch.float64) for (a, b), q in {
    ("x", "y"): (_H, 0.0, 0.0, _H), ("x", "z"): (_H, 0.0, -_H, 0.0),
    ("y", "x"): (_H, 0.0, 0.0, -_H), ("y", "z"): (_H, _H, 0.0, 0.0),
    ("z", "x"): (_H, 0.0, _H, 0.0), ("z", "y"): (_H, -_H, 0.0, 0.0)}.items()}
