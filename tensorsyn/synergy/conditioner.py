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


class MissingKeyError(KeyError):
    """A module's input key is missing; printed as its message (KeyError would quote it)."""

    def __str__(self) -> str:
        return str(self.args[0])


def check_module_inputs(td: TensorDictBase, keys: Sequence, module: str, hints: Mapping | None = None) -> None:
    """Raise a KeyError naming the keys of ``keys`` that ``td`` lacks, the keys it has, and a hint per
    missing key (tensordict's own message would be a generic "inputs are None")."""
    missing = [k for k in keys if k not in td.keys(include_nested=True)]
    if not missing:
        return
    have = sorted(str(k) for k in td.keys(include_nested=True, leaves_only=True))
    notes = [str(hints[k]) for k in missing if hints and k in hints]
    raise MissingKeyError(f"{module} needs {missing}, missing from the TensorDict (it has {have})"
                   + (f"; {'; '.join(notes)}" if notes else ""))


def check_widths(td: TensorDictBase, sizes: Mapping[str, int], module: str) -> None:
    """Raise a ValueError when a condition key's width per row differs from the trained one (a grasp-type
    index where a one-hot was trained, a one-hot over another vocabulary)."""
    for key, width in sizes.items():
        value = td.get(key)
        got = 1 if value.ndim == td.batch_dims else value.shape[-1]
        if got != int(width):
            what = "a number per row" if width == 1 else f"a one-hot of width {width} per row"
            hint = (f"; an index must be one-hot encoded first (tensorsyn.data.schema.one_hot(names, vocabulary))"
                    if got == 1 and width > 1 else "")
            raise ValueError(f"{module}: {key!r} has width {got} per row, but the model was trained on {what}{hint}")


def condition_sizes(td: TensorDictBase, keys: Sequence[str]) -> dict[str, int]:
    """Width of each key's slice of the condition vector, in order."""
    check_keys(td, keys)
    return {key: 1 if td.get(key).ndim == td.batch_dims else td.get(key).shape[-1] for key in keys}


class Conditioner(TensorDictModuleBase):
    """TensorDict module: the configured keys -> ``condition`` (one-hots and scalars, concatenated).

    With ``sizes`` (a trained model's ``dims["condition_sizes"]``) every key's width is checked, so a
    grasp-type index instead of its one-hot fails naming the key, not deep inside a matmul."""

    def __init__(self, keys: Sequence[str], offset: Mapping[str, float] | None = None,
                 sizes: Mapping[str, int] | None = None):
        super().__init__()
        self.keys = [str(k) for k in keys]
        self.offset = dict(offset or {})
        self.sizes = dict(sizes) if sizes is not None else None
        self.in_keys = list(self.keys)
        self.out_keys = [CONDITION]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        check_keys(tensordict, self.keys)
        if self.sizes is not None:
            check_widths(tensordict, self.sizes, "the conditioner")
        return tensordict.set(CONDITION, condition_tensor(tensordict, self.keys, self.offset))
