"""Key contracts of the library's TensorDict modules, TorchRL style (``torchrl/objectives/common.py``).

A module lists the keys it reads and writes as the fields of one ``_AcceptedKeys`` dataclass; the
instance's :attr:`KeyContract.tensor_keys` holds the names in use, :meth:`KeyContract.set_keys` remaps
them, and ``in_keys`` / ``out_keys`` are rebuilt from them, complete, so
``module(td.select(*module.in_keys))`` always works. The ``check_*`` helpers check an input at the
module boundary and raise an error naming the key, what was expected (width, unit, range) and the
value seen, instead of a shape error deep inside a matmul.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey


class MissingKeyError(KeyError):
    """A module's input key is missing; printed as its message (KeyError would quote it)."""

    def __str__(self) -> str:
        return str(self.args[0])


class KeyContract:
    """Mixin for a ``TensorDictModuleBase``: ``tensor_keys``, ``set_keys`` and in/out keys built from them.

    A subclass defines a dataclass ``_AcceptedKeys`` (one field per key, its default the key's
    default name) and :meth:`_keys_in_out`, which returns ``(in_keys, out_keys)`` from
    ``self.tensor_keys``; it calls :meth:`_init_keys` in ``__init__``. A module whose key set depends on
    its configuration (e.g. the conditioner's condition keys) passes ``make_accepted_keys({...})`` to
    :meth:`_init_keys`.
    """

    @dataclasses.dataclass
    class _AcceptedKeys:
        pass

    def _init_keys(self, tensor_keys=None) -> None:
        self._tensor_keys = self._AcceptedKeys() if tensor_keys is None else tensor_keys
        self._defaults = dataclasses.replace(self._tensor_keys)
        self._refresh_keys()

    @property
    def tensor_keys(self):
        """The key names this instance reads and writes (a copy of ``_AcceptedKeys`` with any remaps)."""
        return self._tensor_keys

    def accepted_keys(self) -> tuple[str, ...]:
        """The names :meth:`set_keys` accepts."""
        return tuple(f.name for f in dataclasses.fields(self._tensor_keys))

    def set_keys(self, **remap: NestedKey | None):
        """Read and write other keys, e.g. ``decoder.set_keys(posture=("hand", "q"))``; None restores
        the default. Returns the module, so it chains."""
        accepted = self.accepted_keys()
        unknown = sorted(set(remap) - set(accepted))
        if unknown:
            raise ValueError(f"{type(self).__name__}.set_keys: {unknown} not accepted; accepted keys are {list(accepted)}")
        for name, key in remap.items():
            setattr(self._tensor_keys, name, getattr(self._defaults, name) if key is None else _nested(key))
        self._on_set_keys(remap)
        self._refresh_keys()
        return self

    def _on_set_keys(self, remap: dict) -> None:
        """Forward remaps to wrapped modules (a policy's controller); nothing by default."""

    def _refresh_keys(self) -> None:
        in_keys, out_keys = self._keys_in_out()
        self.in_keys, self.out_keys = list(in_keys), list(out_keys)

    def _keys_in_out(self) -> tuple[Sequence[NestedKey], Sequence[NestedKey]]:
        raise NotImplementedError(f"{type(self).__name__} must define _keys_in_out()")


def make_accepted_keys(defaults: Mapping[str, NestedKey]):
    """An ``_AcceptedKeys`` instance with one field per name of ``defaults``, for a module whose key set
    depends on its configuration (the conditioner's condition keys): ``self._init_keys(make_accepted_keys(...))``."""
    fields = [(name, NestedKey, dataclasses.field(default=key)) for name, key in defaults.items()]
    return dataclasses.make_dataclass("_AcceptedKeys", fields)()


def _nested(key: NestedKey) -> NestedKey:
    if isinstance(key, str):
        return key
    key = tuple(key)
    if not key or not all(isinstance(k, str) for k in key):
        raise ValueError(f"a tensordict key is a string or a tuple of strings; got {key!r}")
    return key[0] if len(key) == 1 else key


def check_present(td: TensorDictBase, keys: Sequence[NestedKey], module: str, hints: dict | None = None) -> None:
    """Raise a :class:`MissingKeyError` naming the keys of ``keys`` that ``td`` lacks, the keys it has,
    and a hint per missing key (``hints`` maps a key to how to provide it)."""
    present = td.keys(include_nested=True)
    missing = [k for k in keys if k not in present]
    if not missing:
        return
    have = sorted(str(k) for k in td.keys(include_nested=True, leaves_only=True))
    notes = [str(hints[k]) for k in missing if hints and k in hints]
    raise MissingKeyError(f"{module} needs {missing}, missing from the TensorDict (it has {have})"
                          + (f"; {'; '.join(notes)}" if notes else ""))


def check_width(td: TensorDictBase, key: NestedKey, width: int, what: str, module: str = "") -> torch.Tensor:
    """``td[key]``, whose last dimension (after the batch dims) is ``width``, or a ValueError naming the
    key, what it holds, the width expected and the shape seen."""
    value = td.get(key)
    if value.ndim <= td.batch_dims or value.shape[-1] != int(width):
        raise ValueError(f"{_who(module)}{key!r} ({what}) has shape {list(value.shape)}; expected width {width} "
                         f"per row: [{', '.join(map(str, td.batch_size))}{', ' if td.batch_dims else ''}{width}]")
    return value


def check_one_hot(td: TensorDictBase, key: NestedKey, module: str = "", vocabulary: Sequence[str] | None = None,
                  value: torch.Tensor | None = None) -> None:
    """Every row of ``td[key]`` (or ``value``) [..., width] is a one-hot (0/1 entries, exactly one 1), or a
    ValueError naming the key, the first bad row and its value."""
    value = td.get(key) if value is None else value
    flat = value.reshape(-1, value.shape[-1])
    good = ((flat == 0) | (flat == 1)).all(-1) & (flat.sum(-1) == 1)
    if bool(good.all()):
        return
    row = int(torch.nonzero(~good)[0])
    labels = f" over {list(vocabulary)}" if vocabulary is not None else ""
    raise ValueError(f"{_who(module)}{key!r} must be a one-hot of width {flat.shape[-1]}{labels} per row (0/1 "
                     f"entries, exactly one 1); row {row} is {flat[row].tolist()} ({int((~good).sum())} of {len(flat)} "
                     f"rows bad)")


def check_rotation_matrix(td: TensorDictBase, key: NestedKey, module: str = "", atol: float = 1e-3,
                          value: torch.Tensor | None = None) -> None:
    """Every finite [..., 3, 3] matrix of ``td[key]`` (or ``value``) is a rotation (R R^T = I, det R = +1 within ``atol``),
    or a ValueError naming the key and the first bad matrix. Non-finite matrices are left to the
    caller's fault handling."""
    value = td.get(key) if value is None else value
    if value.shape[-2:] != (3, 3):
        raise ValueError(f"{_who(module)}{key!r} must hold 3x3 rotation matrices; got shape {list(value.shape)}")
    flat = value.reshape(-1, 3, 3).to(torch.float64)
    finite = torch.isfinite(flat).flatten(-2).all(-1)
    r = torch.where(finite[:, None, None], flat, torch.eye(3, dtype=flat.dtype))
    error = (r @ r.transpose(-1, -2) - torch.eye(3, dtype=r.dtype)).abs().flatten(-2).amax(-1)
    bad = (error > atol) | ((torch.linalg.det(r) - 1).abs() > atol)
    if bool(bad.any()):
        i = int(torch.nonzero(bad)[0])
        raise ValueError(f"{_who(module)}{key!r} must hold rotation matrices (orthonormal, det +1, tolerance {atol}); "
                         f"matrix {i} (of {len(flat)}) is {flat[i].tolist()}, det {float(torch.linalg.det(r[i])):.4g}")


def check_range(td: TensorDictBase, key: NestedKey, lo: float, hi: float, unit: str, module: str = "",
                hint: str = "", value: torch.Tensor | None = None, what: str = "values") -> None:
    """Every finite entry of ``td[key]`` (or of ``value`` derived from it, e.g. force magnitudes; ``what``
    names it) lies in [lo, hi] ``unit``, or a ValueError naming the key, the range, the unit and the
    extreme values seen (``hint``: e.g. what a value out of range suggests)."""
    value = td.get(key) if value is None else value
    finite = value[torch.isfinite(value)]
    if finite.numel() == 0:
        return
    low, high = float(finite.min()), float(finite.max())
    if low >= lo and high <= hi:
        return
    raise ValueError(f"{_who(module)}{key!r} {what} must lie in [{lo:.4g}, {hi:.4g}] {unit}; got {low:.4g} to "
                     f"{high:.4g}" + (f" ({hint})" if hint else ""))


def _who(module: str) -> str:
    return f"{module}: " if module else ""


__all__ = ["KeyContract", "MissingKeyError", "make_accepted_keys", "check_present", "check_width", "check_one_hot",
           "check_rotation_matrix", "check_range"]
