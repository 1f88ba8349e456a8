"""Build the ``condition`` vector from the dataset keys a config names.

The conditioning ablations of the thesis (object shape + size, grasp type + size, ...) are a list
of keys in config; this module is the only place that turns that list into a tensor.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.contracts import KeyContract, check_one_hot, check_present, check_range, make_accepted_keys
from tensorsyn.data.schema import GRASP_SIZE, OBJECT_GRASP_SIZE, OBJECT_SIZE, SIDE_SIZE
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


# Units of the scalar condition keys (tensorsyn/data/schema.py), for the range check's message.
UNITS = {GRASP_SIZE: "m", OBJECT_GRASP_SIZE: "m", SIDE_SIZE: "m", OBJECT_SIZE: "(size label: small 0, medium 0.5, large 1)"}
RANGE_MARGIN = 1.0  # a scalar may lie this many trained spans outside the trained range (not a unit error)


def accepted_range(lo: float, hi: float) -> tuple[float, float]:
    """The range a scalar condition trained on [lo, hi] is accepted in: widened by ``RANGE_MARGIN`` spans
    on each side (by its magnitude when every training grasp had one value). A value in another unit
    (cm for m: x100, degrees for radians: x57) lands far outside; mild extrapolation does not."""
    span = (hi - lo) or max(abs(lo), abs(hi)) or 1.0
    return lo - RANGE_MARGIN * span, hi + RANGE_MARGIN * span


class Conditioner(KeyContract, TensorDictModuleBase):
    """TensorDict module: the configured keys -> ``condition`` (one-hots and scalars, concatenated).

    With ``sizes`` (a trained model's ``dims["condition_sizes"]``) every key's width is checked and a
    one-hot key's rows must be one-hots, so a grasp-type index instead of its one-hot fails naming the
    key, not deep inside a matmul; with ``ranges`` (the model's ``condition_ranges``) a scalar key
    outside its trained range (see :func:`accepted_range`: a grasp size in cm) fails naming the key,
    the range and the unit. ``set_keys`` remaps each condition key (by its name) and ``condition``."""

    def __init__(self, keys: Sequence[str], offset: Mapping[str, float] | None = None,
                 sizes: Mapping[str, int] | None = None, ranges: Mapping[str, tuple[float, float]] | None = None):
        super().__init__()
        self.keys = [str(k) for k in keys]
        self.offset = dict(offset or {})
        self.sizes = dict(sizes) if sizes is not None else None
        self.ranges = dict(ranges or {})
        self._init_keys(make_accepted_keys({**{k: k for k in self.keys}, "condition": CONDITION}))

    def _keys_in_out(self):
        return [getattr(self.tensor_keys, k) for k in self.keys], [self.tensor_keys.condition]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        check_present(tensordict, self.in_keys, "the conditioner")
        source = dict(zip(self.keys, self.in_keys))  # configured name -> the key set_keys points it to
        if self.sizes is not None:
            check_widths(tensordict, {source[key]: width for key, width in self.sizes.items()}, "the conditioner")
            for key, width in self.sizes.items():
                if width > 1:
                    check_one_hot(tensordict, source[key], "the conditioner")
        for key, (lo, hi) in self.ranges.items():
            low, high = accepted_range(lo, hi)
            check_range(tensordict, source[key], low, high, UNITS.get(key, "(the training data's unit)"),
                        "the conditioner", hint=f"the model was trained on {lo:.4g} to {hi:.4g}; another unit?")
        named = tensordict.empty()  # under the configured names, which the offsets use
        for key in self.keys:
            named.set(key, tensordict.get(source[key]))
        return tensordict.set(self.tensor_keys.condition, condition_tensor(named, self.keys, self.offset))
