"""Which grasps and pairs the regrasp experiment uses (thesis 3.2.3: 16 grasps of the box on its
large side, all 120 pairs in both directions)."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from tensorsyn.data import DatasetError, schema


def select_grasps(td: TensorDictBase, manifest: dict, obj: str, side: str, n: int) -> torch.Tensor:
    """Indices of ``n`` verified grasps of ``obj`` on ``side``, taken round-robin over grasp types
    (dataset order within a type), so every type present contributes."""
    names = [o["name"] for o in manifest["objects"]]
    if obj not in names:
        raise DatasetError(f"regrasp.object={obj!r} is not in the dataset's objects {names}")
    sides = manifest["objects"][names.index(obj)]["sides"]
    if side not in sides:
        raise DatasetError(f"regrasp.side={side!r}: object {obj!r} has sides {sides}")
    mask = (td[schema.OBJECT_ID] == names.index(obj)) & (td[schema.SIDE_ID] == sides.index(side))
    if schema.VERIFIED in td.keys():
        mask &= td[schema.VERIFIED]
    rows = torch.nonzero(mask).squeeze(-1)
    if len(rows) < n:
        raise DatasetError(f"regrasp.n_grasps={n}: the dataset has only {len(rows)} verified grasps of {obj!r} side {side!r}")
    types = td[schema.GRASP_TYPE][rows].argmax(-1)
    queues = [rows[types == t].tolist() for t in types.unique().tolist()]
    chosen: list[int] = []
    while len(chosen) < n:
        for q in queues:
            if q and len(chosen) < n:
                chosen.append(q.pop(0))
    return torch.tensor(sorted(chosen))


def ordered_pairs(n: int, pairs: int | Sequence[Sequence[int]] | None = None) -> np.ndarray:
    """[P, 2] (start, goal) indices into the ``n`` grasps: every ordered pair (``None``), ``pairs``
    of them evenly spread over that list (an int), or the given list of index pairs."""
    every = np.array([(i, j) for i in range(n) for j in range(n) if i != j], dtype=int).reshape(-1, 2)
    if pairs is None:
        return every
    if isinstance(pairs, int):
        if not 1 <= pairs <= len(every):
            raise ValueError(f"regrasp.pairs={pairs}: expected 1..{len(every)} (or null for all)")
        return every[np.linspace(0, len(every) - 1, pairs).round().astype(int)]
    out = np.asarray([list(p) for p in pairs], dtype=int)
    if out.ndim != 2 or out.shape[1] != 2 or out.min() < 0 or out.max() >= n or np.any(out[:, 0] == out[:, 1]):
        raise ValueError(f"regrasp.pairs={pairs}: expected [start, goal] pairs of distinct indices in 0..{n - 1}")
    return out


def grasp_type_names(td: TensorDictBase, vocabulary: list[str]) -> list[str]:
    """Each grasp's type name; ``vocabulary`` is the one-hot's (``hand.grasp_type_names`` for a dataset loaded with the hand)."""
    return schema.decode(td[schema.GRASP_TYPE], vocabulary)


def thumb_opposed(hand, grasp_type: str) -> bool:
    """Whether ``grasp_type`` touches the object with the thumb: the digit of the grasp size's first
    fingertip (``grasp_size_tips``: thumb tip to index tip). A grasp without it (adduction grip)
    holds the object between two fingers."""
    thumb = set(hand.digits.get(hand.grasp_size_tips[0], ()))
    spec = hand.grasp_type_specs[grasp_type]
    return any(hand.contact_points[p].body in thumb for p in spec.contacts)
