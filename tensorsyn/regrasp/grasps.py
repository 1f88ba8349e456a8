"""Which grasps and pairs the regrasp experiment uses (thesis 3.2.3: 16 grasps of the box on its
large side, all 120 pairs in both directions)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from tensorsyn.data import DatasetError, schema


SELECTIONS = ("round_robin", "dataset_order")


def select_grasps(td: TensorDictBase, manifest: dict, obj: str, side: str, n: int,
                  grasp_types: Sequence[str] | None = None, selection: str = "round_robin") -> torch.Tensor:
    """Indices of ``n`` verified grasps of ``obj`` on ``side`` (of ``grasp_types`` only, if given),
    taken round-robin over grasp types (dataset order within a type), so every type present
    contributes, or the first ``n`` in dataset order (``selection="dataset_order"``)."""
    names = [o["name"] for o in manifest["objects"]]
    if obj not in names:
        raise DatasetError(f"grasp_set.object={obj!r} is not in the dataset's objects {names}")
    sides = manifest["objects"][names.index(obj)]["sides"]
    if side not in sides:
        raise DatasetError(f"grasp_set.side={side!r}: object {obj!r} has sides {sides}")
    if selection not in SELECTIONS:
        raise ValueError(f"grasp_set.selection={selection!r}: expected one of {list(SELECTIONS)}")
    mask = (td[schema.OBJECT_ID] == names.index(obj)) & (td[schema.SIDE_ID] == sides.index(side))
    if schema.VERIFIED in td.keys():
        mask &= td[schema.VERIFIED]
    vocabulary = list(manifest["grasp_types"])
    have = {t: c for t, c in zip(vocabulary, td[schema.GRASP_TYPE][mask].sum(0).int().tolist()) if c > 0}
    if grasp_types is not None:
        schema.check_labels(list(grasp_types), vocabulary, "grasp_set.grasp_types")
        mask &= torch.isin(td[schema.GRASP_TYPE].argmax(-1), torch.tensor([vocabulary.index(t) for t in grasp_types]))
    rows = torch.nonzero(mask).squeeze(-1)
    if len(rows) < n:
        which = f" of types {list(grasp_types)}" if grasp_types is not None else ""
        lacking = [t for t in grasp_types or () if t not in have]
        raise DatasetError(f"grasp_set.n_grasps={n}: the dataset has only {len(rows)} verified grasps{which} "
                           f"of {obj!r} side {side!r} (it has there, per type: {have or 'none'}"
                           + (f"; none of {lacking})" if lacking else ")"))
    if selection == "dataset_order":
        return rows[:n].clone()
    types = td[schema.GRASP_TYPE][rows].argmax(-1)
    queues = [rows[types == t].tolist() for t in types.unique().tolist()]
    chosen: list[int] = []
    while len(chosen) < n:
        for q in queues:
            if q and len(chosen) < n:
                chosen.append(q.pop(0))
    return torch.tensor(sorted(chosen))


@dataclass
class GraspSet:
    """The grasps a regrasp experiment pairs up (``conf/grasp_set/*.yaml``): ``n_grasps`` verified
    grasps of ``object`` on ``side``, of ``grasp_types`` (None: every type the dataset has there),
    chosen by ``selection`` (:func:`select_grasps`)."""

    object: str = "box_large"
    side: str = "x"
    grasp_types: list[str] | None = None
    n_grasps: int = 16
    selection: str = "round_robin"

    def __post_init__(self) -> None:
        self.grasp_types = list(self.grasp_types) if self.grasp_types is not None else None
        if self.selection not in SELECTIONS:
            raise ValueError(f"grasp_set.selection={self.selection!r}: expected one of {list(SELECTIONS)}")
        if self.n_grasps < 2:
            raise ValueError(f"grasp_set.n_grasps={self.n_grasps}: a regrasp needs at least 2 grasps")

    def select(self, td: TensorDictBase, manifest: dict) -> torch.Tensor:
        """Row indices into ``td`` of the set's grasps (sorted)."""
        return select_grasps(td, manifest, self.object, self.side, self.n_grasps, self.grasp_types, self.selection)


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
    """Whether ``grasp_type`` touches the object with the thumb (the digit of the hand YAML's
    ``roles.thumb``). A grasp without it (adduction grip) holds the object between two fingers."""
    thumb = set(hand.digits[hand.role_digit("thumb")])
    spec = hand.grasp_type_specs[grasp_type]
    return any(hand.contact_points[p].body in thumb for p in spec.contacts)
