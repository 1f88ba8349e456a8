"""Build the ``condition`` vector from the dataset keys a config names.

The conditioning ablations of the thesis (object shape + size, grasp type + size, ...) are a list
of keys in config; this module is the only place that turns that list into a tensor.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.synergy.keys import CONDITION


def check_keys(td: TensorDictBase, keys: Sequence[str], what: str = "condition key") -> None:
    """Raise a ValueError naming the first of ``keys`` that ``td`` lacks, and the keys it has."""
    available = sorted(str(k) for k in td.keys())
    for key in keys:
        if key not in td.keys():
            raise ValueError(f"{what} {key!r} is not in the dataset; available keys: {available}")


def condition_tensor(
    td: TensorDictBase, keys: Sequence[str], offset: Mapping[str, float] | None = None
) -> torch.Tensor:
    """[*batch, width] concatenation of ``td[key]`` (scalars unsqueezed), each plus ``offset[key]``.

    ``offset`` shifts a label before it is used, e.g. ``{"object_size": -0.5}`` for the firmer
    regrasps of thesis 3.2.3.
    """
    check_keys(td, keys)
    offset = dict(offset or {})
    unknown = set(offset) - set(keys)
    if unknown:
        raise ValueError(f"condition offsets {sorted(unknown)} are not condition keys {list(keys)}")
    parts = []
    for key in keys:
        value = td.get(key).to(torch.float32)
        if value.ndim == td.batch_dims:
            value = value.unsqueeze(-1)
        parts.append(value + offset[key] if key in offset else value)
    if not parts:
        return torch.zeros(*td.batch_size, 0)
    return torch.cat(parts, dim=-1)


def condition_sizes(td: TensorDictBase, keys: Sequence[str]) -> dict[str, int]:
    """Width of each key's slice of the condition vector, in order."""
    check_keys(td, keys)
    return {key: 1 if td.get(key).ndim == td.batch_dims else td.get(key).shape[-1] for key in keys}


class Conditioner(TensorDictModuleBase):
    """TensorDict module: the configured keys -> ``condition`` (one-hots and scalars, concatenated)."""

    def __init__(self, keys: Sequence[str], offset: Mapping[str, float] | None = None):
        super().__init__()
        self.keys = [str(k) for k in keys]
        self.offset = dict(offset or {})
        self.in_keys = list(self.keys)
        self.out_keys = [CONDITION]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict.set(CONDITION, condition_tensor(tensordict, self.keys, self.offset))
