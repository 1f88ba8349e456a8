"""Grasp datasets on disk: a directory with the TensorDict (memmap files) and a ``manifest.json``.

A dataset is written whole or not at all (built in a temporary sibling directory, then renamed
into place), is checked against :mod:`tensorsyn.data.schema` whenever it is written or read, and
carries a fingerprint so a run manifest can prove which data it was trained on.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase

from tensorsyn.data import schema as S
from tensorsyn.runs import read_json

MANIFEST_FILE = "manifest.json"
TENSORS_DIR = "tensors"

UNITS = {
    S.POSTURE: "rad", S.MEASURED_POSTURE: "rad", S.START_POSTURE: "rad", S.CONTACT_POSTURE: "rad",
    S.DIRECTIONS_HELD: "count of 6", S.WORST_DISPLACEMENT: "m", S.START_PENETRATION: "m",
    S.GRASP_TYPE: "one-hot over grasp_types", S.OBJECT_SHAPE: "one-hot over object_shapes",
    S.OBJECT_SIZE: "label in [0, 1] (small 0, medium 0.5, large 1)",
    S.SIDE_SIZE: "m", S.GRASP_SIZE: "m", S.OBJECT_GRASP_SIZE: "m", S.POSITION: "m",
    S.ROTATION: "unit quaternion (w, x, y, z)",
    S.OBJECT_ID: "index into objects", S.SIDE_ID: "index into the object's sides",
    S.VERIFIED: "bool",
}

# Per-grasp shape ("joints" / "types" stand for the hand's joint and grasp-type counts) and dtype of
# every key the schema defines.
_FIELDS = {
    S.POSTURE: (("joints",), torch.float32),
    S.MEASURED_POSTURE: (("joints",), torch.float32),
    S.START_POSTURE: (("joints",), torch.float32),
    S.CONTACT_POSTURE: (("joints",), torch.float32),
    S.DIRECTIONS_HELD: ((), torch.int64),
    S.WORST_DISPLACEMENT: ((), torch.float32),
    S.START_PENETRATION: ((), torch.float32),
    S.GRASP_TYPE: (("types",), torch.float32),
    S.OBJECT_SHAPE: ((len(S.OBJECT_SHAPES),), torch.float32),
    S.OBJECT_SIZE: ((), torch.float32),
    S.SIDE_SIZE: ((), torch.float32),
    S.GRASP_SIZE: ((), torch.float32),
    S.OBJECT_GRASP_SIZE: ((), torch.float32),
    S.POSITION: ((3,), torch.float32),
    S.ROTATION: ((4,), torch.float32),
    S.OBJECT_ID: ((), torch.int64),
    S.SIDE_ID: ((), torch.int64),
    S.VERIFIED: ((), torch.bool),
}
_ONE_HOT = (S.GRASP_TYPE, S.OBJECT_SHAPE)
# Manifest fields every dataset has; the caller must give the first three, the others default to null.
_CALLER_FIELDS = ("hand", "joints", "grasp_types")
_OPTIONAL_FIELDS = {"seed": None, "generator_version": None, "objects": []}


class DatasetError(ValueError):
    """A dataset or grasp file that does not match the schema; the message names file, row and field."""


def _fail(source: Any, key: str, problem: str, row: int | None = None) -> DatasetError:
    where = f"grasp {row}, " if row is not None else ""
    return DatasetError(f"{source}: {where}field {key!r}: {problem}")


def check_tensors(td: TensorDictBase, n_joints: int, source: Any, n_objects: int | None = None, *,
                  n_grasp_types: int) -> None:
    """Raise :class:`DatasetError` unless ``td`` holds a non-empty dataset in the schema's keys,
    shapes, dtypes, one-hot encodings (``n_grasp_types`` wide for ``grasp_type``) and finite values;
    ``object_id`` is checked against ``n_objects`` when given. Keys the schema does not define are allowed."""
    if td.batch_dims != 1 or td.batch_size[0] == 0:
        raise DatasetError(f"{source}: empty dataset (batch size {list(td.batch_size)}); need at least one grasp")
    missing = [k for k in S.REQUIRED_KEYS if k not in td.keys()]
    if missing:
        raise DatasetError(f"{source}: missing required fields {missing}")
    for key, (shape, dtype) in _FIELDS.items():
        if key not in td.keys():
            continue
        value = td.get(key)
        want = tuple({"joints": n_joints, "types": n_grasp_types}.get(d, d) for d in shape)
        if not isinstance(value, torch.Tensor) or tuple(value.shape[1:]) != want or value.dtype != dtype:
            got = _describe(value.dtype, value.shape[1:]) if isinstance(value, torch.Tensor) else type(value).__name__
            raise _fail(source, key, f"expected {_describe(dtype, want)} per grasp, got {got}")
        flat = value.reshape(len(value), -1)
        if value.is_floating_point():
            _first_bad(source, key, ~torch.isfinite(flat).all(1), "non-finite value")
        if key in _ONE_HOT:
            _first_bad(source, key, ~(((flat == 0) | (flat == 1)).all(1) & (flat.sum(1) == 1)), "not one-hot")
    _first_bad(source, S.OBJECT_SIZE, (td[S.OBJECT_SIZE] < 0) | (td[S.OBJECT_SIZE] > 1), "outside [0, 1]")
    if S.ROTATION in td.keys():
        _first_bad(source, S.ROTATION, (td[S.ROTATION].norm(dim=-1) - 1).abs() > 1e-3, "not a unit quaternion")
    if S.OBJECT_ID in td.keys() and n_objects is not None:
        if not n_objects:
            raise _fail(source, S.OBJECT_ID, "present but the manifest lists no objects")
        _first_bad(source, S.OBJECT_ID, (td[S.OBJECT_ID] < 0) | (td[S.OBJECT_ID] >= n_objects),
                   f"outside the {n_objects} manifest objects")


def _describe(dtype: torch.dtype, shape) -> str:
    return f"{str(dtype).removeprefix('torch.')}{list(shape)}"


def _first_bad(source: Any, key: str, bad: torch.Tensor, problem: str) -> None:
    if bad.any():
        row = int(bad.nonzero()[0, 0])
        raise _fail(source, key, f"{problem} ({int(bad.sum())} grasps)", row=row)


def dataset_fingerprint(td: TensorDictBase) -> str:
    """sha256 over every leaf's key, dtype, shape and bytes, keys in sorted order: equal iff bit-for-bit equal."""
    h = hashlib.sha256()
    for key in sorted(td.keys(include_nested=True, leaves_only=True), key=lambda k: (k,) if isinstance(k, str) else k):
        t = td.get(key).detach().cpu().contiguous()
        h.update(json.dumps([key, str(t.dtype), list(t.shape)]).encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def _counts(td: TensorDictBase, grasp_types: list[str]) -> dict[str, Any]:
    def per(key, names):
        return {n: int(c) for n, c in zip(names, td[key].sum(0).round().long().tolist())}

    counts = {"grasps": int(td.batch_size[0]), "grasp_type": per(S.GRASP_TYPE, grasp_types),
              "object_shape": per(S.OBJECT_SHAPE, S.OBJECT_SHAPES)}
    if S.VERIFIED in td.keys():
        counts["verified"] = int(td[S.VERIFIED].sum())
    return counts


def save_dataset(td: TensorDictBase, path: str | Path, manifest: dict[str, Any]) -> Path:
    """Write ``td`` and its manifest to the directory ``path``, replacing any dataset there only once
    the new one is complete. ``manifest`` needs ``hand``, ``joints`` and ``grasp_types`` (the
    vocabulary of the ``grasp_type`` one-hot, normally ``hand.grasp_type_names``); ``seed``,
    ``generator_version`` and ``objects`` default to null/[]; extra fields are kept. Schema version,
    the object vocabularies, units, counts and fingerprint are computed here and override the caller's."""
    path = Path(path)
    missing = [k for k in _CALLER_FIELDS if k not in manifest]
    if missing:
        raise ValueError(f"save_dataset({path}): manifest lacks {missing}")
    manifest = {"hand": manifest["hand"], "joints": list(manifest["joints"]),
                "grasp_types": [str(t) for t in manifest["grasp_types"]], **_OPTIONAL_FIELDS,
                **{k: v for k, v in manifest.items() if k not in _CALLER_FIELDS}}
    _check_vocabulary(manifest["grasp_types"], f"save_dataset({path}): manifest grasp_types")
    check_tensors(td, len(manifest["joints"]), f"dataset to save at {path}", len(manifest["objects"] or []),
                  n_grasp_types=len(manifest["grasp_types"]))
    manifest.update(schema_version=S.SCHEMA_VERSION, object_shapes=list(S.OBJECT_SHAPES),
                    size_labels=dict(S.SIZE_LABELS), units=UNITS,
                    counts=_counts(td, manifest["grasp_types"]), fingerprint=dataset_fingerprint(td))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex}")
    try:
        tmp.mkdir()
        td.memmap(tmp / TENSORS_DIR, copy_existing=True)
        with open(tmp / MANIFEST_FILE, "w") as f:
            json.dump(manifest, f, indent=2)
        _swap_into_place(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def _swap_into_place(tmp: Path, path: Path) -> None:
    """Rename ``tmp`` to ``path``. An existing dataset is exchanged with the new one in one atomic
    ``renameat2(RENAME_EXCHANGE)`` (Linux), so a reader sees the old dataset or the new one, never
    none; elsewhere the old one is moved aside first and restored if the rename fails."""
    if not path.exists():
        os.replace(tmp, path)
        return
    if _exchange(tmp, path):
        shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old dataset
        return
    old = path.with_name(f".{path.name}.old-{uuid.uuid4().hex}")
    os.replace(path, old)
    try:
        os.replace(tmp, path)
    except BaseException:
        os.replace(old, path)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths with Linux ``renameat2(..., RENAME_EXCHANGE)``; False if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def load_dataset(path: str | Path, hand=None) -> tuple[TensorDict, dict[str, Any]]:
    """Read a dataset written by :func:`save_dataset` into memory and check it against the schema,
    its own manifest (vocabularies, counts, fingerprint) and, if given, ``hand``'s joint order.

    With a ``hand``, the ``grasp_type`` one-hot is returned over ``hand.grasp_type_names`` (re-encoded
    if the dataset used a subset or another order of them; ``grasp_types_on_disk`` then records the
    stored vocabulary); a grasp type the hand does not declare is a :class:`DatasetError`."""
    path = Path(path)
    manifest_file = path / MANIFEST_FILE
    if not manifest_file.is_file():
        raise FileNotFoundError(f"{path}: not a tensorsyn dataset (no {MANIFEST_FILE})")
    try:
        manifest = read_json(manifest_file)
    except ValueError as e:  # names the file
        raise DatasetError(str(e)) from None
    _check_manifest(manifest, manifest_file, hand)
    try:
        stored = TensorDict.load_memmap(path / TENSORS_DIR, mode="r", allow_pickle=False)
    except Exception as e:
        raise DatasetError(f"{path / TENSORS_DIR}: cannot read the tensors ({type(e).__name__}: {e})") from None
    td = stored.clone()
    del stored
    check_tensors(td, len(manifest["joints"]), path, len(manifest["objects"] or []),
                  n_grasp_types=len(manifest["grasp_types"]))
    if td.batch_size[0] != manifest["counts"]["grasps"]:
        raise DatasetError(f"{manifest_file}: counts.grasps is {manifest['counts']['grasps']} "
                           f"but {path / TENSORS_DIR} holds {td.batch_size[0]} grasps")
    if dataset_fingerprint(td) != manifest["fingerprint"]:
        raise DatasetError(f"{path / TENSORS_DIR}: tensors do not match the fingerprint in {manifest_file}; "
                           "the dataset was modified or is corrupt")
    if hand is not None and list(manifest["grasp_types"]) != list(hand.grasp_type_names):
        td, manifest = _to_hand_vocabulary(td, manifest, hand, manifest_file)
    return td, manifest


def _check_vocabulary(types: Any, source: Any) -> None:
    if not isinstance(types, list) or not types or not all(isinstance(t, str) for t in types) or len(set(types)) != len(types):
        raise DatasetError(f"{source}: grasp_types must be a non-empty list of distinct names, got {types!r}")


def _to_hand_vocabulary(td: TensorDict, manifest: dict[str, Any], hand, source: Path) -> tuple[TensorDict, dict[str, Any]]:
    stored = list(manifest["grasp_types"])
    used = [t for t, n in manifest["counts"]["grasp_type"].items() if n > 0]
    unknown = [t for t in used if t not in hand.grasp_type_names]
    if unknown:
        raise DatasetError(f"{source}: grasp types {unknown} are not declared by hand {hand.name!r} "
                           f"(conf/hand/{hand.name}.yaml grasp_types: {hand.grasp_type_names})")
    names = S.decode(td[S.GRASP_TYPE], stored)
    td.set(S.GRASP_TYPE, S.one_hot(names, hand.grasp_type_names, f"hand {hand.name!r} grasp types"))
    return td, {**manifest, "grasp_types": list(hand.grasp_type_names), "grasp_types_on_disk": stored}


def _check_manifest(manifest: Any, source: Path, hand) -> None:
    required = ("hand", "joints", "objects", "schema_version", "grasp_types", "object_shapes", "counts", "fingerprint")
    missing = [k for k in required if not isinstance(manifest, dict) or k not in manifest]
    if missing:
        raise DatasetError(f"{source}: manifest lacks fields {missing}")
    if manifest["schema_version"] != S.SCHEMA_VERSION:
        raise DatasetError(f"{source}: schema_version {manifest['schema_version']!r}; "
                           f"this tensorsyn reads schema version {S.SCHEMA_VERSION}")
    _check_vocabulary(manifest["grasp_types"], f"{source}: field 'grasp_types'")
    if list(manifest["object_shapes"]) != list(S.OBJECT_SHAPES):
        raise DatasetError(f"{source}: field 'object_shapes' is {manifest['object_shapes']}, but the one-hot "
                           f"encoding of this tensorsyn is {list(S.OBJECT_SHAPES)}")
    if hand is not None and list(manifest["joints"]) != list(hand.joints):
        raise DatasetError(f"{source}: joint order of dataset hand {manifest['hand']!r} {manifest['joints']} "
                           f"differs from hand {hand.name!r} joints {list(hand.joints)}")


def bundled_dataset_path(hand_name: str = "shadow", *, must_exist: bool = True) -> Path:
    """Where the dataset shipped with tensorsyn for ``hand_name`` lives (``launchers/datagen.py`` writes it)."""
    path = Path(__file__).resolve().parents[1] / "assets" / "datasets" / f"{hand_name}_precision"
    if must_exist and not (path / MANIFEST_FILE).is_file():
        raise FileNotFoundError(f"no bundled dataset for hand {hand_name!r} at {path}; "
                                f"generate it with `python launchers/datagen.py hand={hand_name}`")
    return path


def _size_name(value: float) -> str:
    return next((n for n, v in S.SIZE_LABELS.items() if v == value), f"{value:g}")


def summarize(td: TensorDictBase, manifest: dict[str, Any]) -> str:
    """A printable table: grasps per grasp type (rows) and object shape/size label (columns), with
    each type's grasp-size range in cm and, if present, its verified fraction."""
    gtype = td[S.GRASP_TYPE].argmax(-1)
    combo_keys = torch.stack([td[S.OBJECT_SHAPE].argmax(-1).double(), td[S.OBJECT_SIZE].double()], -1)
    combos, combo = combo_keys.unique(dim=0, return_inverse=True)
    grasp_types = list(manifest["grasp_types"])
    table = torch.zeros(len(grasp_types), len(combos), dtype=torch.long)
    table.index_put_((gtype, combo), torch.ones_like(gtype), accumulate=True)
    verified = td.get(S.VERIFIED, None)
    header = ["grasp type", *(f"{S.OBJECT_SHAPES[int(s)]}/{_size_name(v)}" for s, v in combos.tolist()),
              "total", "grasp size (cm)"] + (["verified"] if verified is not None else [])
    rows = []
    for name, counts, mask in [*((n, table[g], gtype == g) for g, n in enumerate(grasp_types)),
                               ("total", table.sum(0), torch.ones_like(gtype, dtype=torch.bool))]:
        cells = [name, *map(str, counts.tolist()), str(int(mask.sum()))]
        if S.GRASP_SIZE in td.keys() and mask.any():
            cm = td[S.GRASP_SIZE][mask] * 100
            cells.append(f"{cm.min():.1f}-{cm.max():.1f}")
        else:
            cells.append("-")
        if verified is not None:
            cells.append(f"{verified[mask].float().mean():.2f}" if mask.any() else "-")
        rows.append(cells)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
             for r in [header, *rows]]
    title = (f"hand {manifest.get('hand')}: {td.batch_size[0]} grasps, seed {manifest.get('seed')}, "
             f"generator {manifest.get('generator_version')}, fingerprint {dataset_fingerprint(td)[:12]}")
    return "\n".join([title, *lines])
