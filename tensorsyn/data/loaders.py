"""Load a user's own grasps (teleoperation, motion capture) from CSV or NPZ into the dataset schema.

File schema, one grasp per CSV row / NPZ array entry:

- one column per joint, named exactly as in ``hand.joints`` (``robot0:FFJ3``) or without the
  prefix before ``:`` (``FFJ3``); every joint must be present. Angles in radians, or degrees with
  ``angle_unit="deg"``, within the hand's MJCF joint limits (1e-6 rad tolerance; ``clip=True``
  clips instead of failing). A radians file with an angle beyond 2*pi looks like degrees and is
  refused even with ``clip=True`` (clipping would turn it into garbage).
- Joint names are trusted: two swapped headers (``FFJ3`` / ``MFJ3``) cannot be told from the values.
  What can be checked is: every angle within its joint's range, and each ``coupled`` joint of the
  hand config following its driver (``J0 = ratio * J1``, within :data:`COUPLING_TOLERANCE`): a file
  where it does not gets a warning naming the joints (swapped headers, or another hand's order).
- ``grasp_type``: one of the hand's grasp types (``hand.grasp_type_names``, its YAML's ``grasp_types``).
- ``object_shape``: one of :data:`~tensorsyn.data.schema.OBJECT_SHAPES`.
- ``object_size``: a number in [0, 1] or ``small`` / ``medium`` / ``large`` (0, 0.5, 1).
- optional ``side_size`` (object width along the opposition axis) and ``grasp_size`` (thumb-tip to
  index-tip distance), in metres, in [0, 1). A missing ``grasp_size`` is computed by forward kinematics.

CSV: a header row with these names, any column order. NPZ: either ``posture`` [N, n_joints] with
``joint_names`` [n_joints], or one [N] array per joint; labels as [N] string arrays.
No other columns are accepted, so a typo fails loudly instead of being ignored. A file's problems
are reported together, in one :class:`DatasetError` (up to :data:`MAX_PROBLEMS` of them, each
naming the row -- CSV: 1-based data row and file line; NPZ: 0-based index -- and the column), so a
file with four defects takes one round, not four. ``angle_unit="deg"`` on a file whose angles all
lie within +-pi warns that it looks like radians.
"""

from __future__ import annotations

import csv
import math
import os
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase

from tensorsyn.data import schema as S
from tensorsyn.data.store import DatasetError, bundled_dataset_path, check_tensors, dataset_fingerprint, load_dataset
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.hands.mjcf import joint_limits

LABEL_COLUMNS = (S.GRASP_TYPE, S.OBJECT_SHAPE, S.OBJECT_SIZE)
OPTIONAL_COLUMNS = (S.SIDE_SIZE, S.GRASP_SIZE)
ANGLE_UNITS = ("rad", "deg")
LIMIT_TOLERANCE = 1e-6  # rad: MJCF limits are float32 in the model, users write them in decimal
MAX_PROBLEMS = 20       # problems listed in one error; the count says how many there are in all
COUPLING_TOLERANCE = 0.15  # rad: Shadow's J0-J1 tendon has +-1 mm of slack, 0.001 / 0.00705 = 0.14 rad of J0


@dataclass
class _Table:
    """A file's raw columns before any checking; the CSV and NPZ readers both produce one."""

    path: Path
    columns: dict[str, np.ndarray]  # name as in the file -> [n_rows] values (str for CSV)
    n_rows: int
    row_name: Callable[[int], str]  # 0-based row -> how the user finds it in the file
    problems: list[str] = field(default_factory=list)
    n_problems: int = 0

    def _where(self, problem: str, column: str | None, row: int | None) -> str:
        where = [self.row_name(row)] if row is not None else []
        where += [f"column {column!r}"] if column is not None else []
        return f"{', '.join(where) + ': ' if where else ''}{problem}"

    def error(self, problem: str, column: str | None = None, row: int | None = None) -> DatasetError:
        """A problem that stops reading the file at once (its structure is broken)."""
        return DatasetError(f"{self.path}: {self._where(problem, column, row)}")

    def note(self, problem: str, column: str | None = None, row: int | None = None) -> None:
        """A problem with a value: collected, reported with the others by :meth:`check`."""
        self.n_problems += 1
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(self._where(problem, column, row))

    def check(self) -> None:
        if self.n_problems == 1:
            raise DatasetError(f"{self.path}: {self.problems[0]}")
        if self.n_problems:
            shown = "" if self.n_problems <= MAX_PROBLEMS else f" (the first {MAX_PROBLEMS})"
            raise DatasetError(f"{self.path}: {self.n_problems} problems{shown}:\n  " + "\n  ".join(self.problems))


def _read_csv(path: Path) -> _Table:
    rows, lines = [], []
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            for cells in reader:
                if cells:  # blank lines carry no grasp
                    rows.append([c.strip() for c in cells])
                    lines.append(reader.line_num)
    except (UnicodeDecodeError, csv.Error) as e:
        raise DatasetError(f"{path}: cannot read as UTF-8 CSV ({e})") from None
    if not header:
        raise DatasetError(f"{path}: empty file (no header row)")
    header = [h.strip() for h in header]
    table = _Table(path, {}, len(rows), lambda i: f"row {i + 1} (line {lines[i]})")
    if len(set(header)) != len(header):
        raise table.error(f"duplicate columns {sorted({h for h in header if header.count(h) > 1})}")
    for i, cells in enumerate(rows):
        if len(cells) != len(header):
            table.note(f"{len(cells)} cells but the header has {len(header)} columns", row=i)
    table.check()
    table.columns = {h: np.array([r[j] for r in rows], dtype=str) for j, h in enumerate(header)}
    return table


def _read_npz(path: Path) -> _Table:
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except Exception as e:  # not a zip, pickled object arrays, truncated entries
        raise DatasetError(f"{path}: cannot read as NPZ ({type(e).__name__}: {e})") from None
    table = _Table(path, {}, 0, lambda i: f"index {i}")
    if "posture" in arrays:
        posture, names = arrays.pop("posture"), arrays.pop("joint_names", None)
        if names is None:
            raise table.error("array 'posture' needs an array 'joint_names' naming its columns")
        if posture.ndim != 2 or names.shape != (posture.shape[1],):
            raise table.error(f"array 'posture' {list(posture.shape)} and 'joint_names' {list(names.shape)} "
                              "must be [N, n_joints] and [n_joints]")
        for j, name in enumerate(names.astype(str).tolist()):
            if name in arrays:
                raise table.error("given both in 'posture' and as its own array", column=name)
            arrays[name] = posture[:, j]
    first = next(iter(arrays), None)
    table.n_rows = len(arrays[first]) if first is not None and arrays[first].ndim else 0
    for name, a in arrays.items():
        if a.shape != (table.n_rows,):
            raise table.error(f"array of shape {list(a.shape)}; expected [{table.n_rows}] like {first!r}", column=name)
    table.columns = arrays
    return table


def _joint_aliases(hand: HandSpec) -> dict[str, str]:
    """Accepted column name -> joint: the full name, and the name after its prefix when unambiguous."""
    short = [j.split(":", 1)[-1] for j in hand.joints]
    aliases = {s: j for s, j in zip(short, hand.joints) if short.count(s) == 1}
    return {**aliases, **{j: j for j in hand.joints}}


def _numbers(table: _Table, column: str, named: dict[str, float] | None = None) -> np.ndarray:
    """The column as float64 (``named`` maps words to numbers); a non-numeric or non-finite cell is a
    problem (and NaN here, so later checks skip it)."""
    values, unreadable = np.full(table.n_rows, np.nan), np.zeros(table.n_rows, bool)
    for i, cell in enumerate(table.columns[column].tolist()):
        cell = cell.strip() if isinstance(cell, str) else cell
        try:
            values[i] = named[cell] if named and cell in named else float(cell)
        except (TypeError, ValueError):
            words = f" or one of {', '.join(named)}" if named else ""
            table.note(f"{cell!r} is not a number{words}", column, i)
            unreadable[i] = True
    _reject(table, column, values, ~np.isfinite(values) & ~unreadable, "not a finite number")
    values[~np.isfinite(values)] = np.nan
    return values


def _reject(table: _Table, column: str, values: np.ndarray, bad: np.ndarray, problem: str) -> None:
    """Note every row where ``bad`` holds."""
    for i in np.flatnonzero(bad).tolist():
        table.note(f"{values[i]:g} is {problem}", column, i)


def _labels(table: _Table, column: str, vocabulary) -> np.ndarray:
    """Indices into ``vocabulary`` of the column's strings; an unknown one fails listing the valid ones."""
    cells = [c.strip() for c in table.columns[column].astype(str).tolist()]
    index = {name: i for i, name in enumerate(vocabulary)}
    for i, cell in enumerate(cells):
        if cell not in index:
            table.note(f"unknown label {cell!r}; valid: {', '.join(vocabulary)}", column, i)
    return np.array([index.get(c, 0) for c in cells], dtype=np.int64)


def _object_size(table: _Table) -> np.ndarray:
    values = _numbers(table, S.OBJECT_SIZE, named=S.SIZE_LABELS)
    _reject(table, S.OBJECT_SIZE, values, (values < 0) | (values > 1), "outside [0, 1]")
    return values


def _posture(table: _Table, hand: HandSpec, columns: dict[str, str], angle_unit: str, clip: bool) -> np.ndarray:
    """[N, n_joints] radians in the hand's joint order, checked against (or clipped to) the joint limits."""
    to_rad = math.pi / 180 if angle_unit == "deg" else 1.0
    limits = joint_limits(hand).double().numpy()
    raw = np.stack([_numbers(table, columns[j]) for j in hand.joints], axis=1)
    largest = float(np.nanmax(np.abs(raw))) if np.isfinite(raw).any() else 0.0
    if angle_unit == "deg" and 0 < largest <= math.pi:
        warnings.warn(f"{table.path}: angle_unit=deg, but every joint angle is within +-pi (largest {largest:g}): "
                      "the file looks like radians; pass angle_unit=rad if it is", stacklevel=3)
    posture = raw * to_rad
    low, high = limits[:, 0] - LIMIT_TOLERANCE, limits[:, 1] + LIMIT_TOLERANCE
    bad = (posture < low) | (posture > high)
    degrees = angle_unit == "rad" and largest > 2 * math.pi  # no hand joint turns more than once
    if degrees:
        table.note(f"angles up to {largest:g} rad, more than a full turn: the file looks like degrees; pass "
                   "angle_unit=deg (data.angle_unit=deg) if it is, or convert it (radians = degrees * pi / 180)"
                   + ("; clip=True would only clip them to the joint limits" if clip else ""))
    if bad.any() and clip and not degrees:
        warnings.warn(f"{table.path}: clipped {int(bad.sum())} joint angles in {int(bad.any(1).sum())} grasps "
                      f"to the joint limits of hand {hand.name!r}", stacklevel=3)
    elif bad.any() and not clip:
        for i, j in np.argwhere(bad).tolist():
            lo, hi = limits[j] / to_rad
            table.note(f"{raw[i, j]:g} {angle_unit} is outside the joint limits [{lo:g}, {hi:g}] {angle_unit} "
                       f"of hand {hand.name!r} (pass clip=True to clip)", columns[hand.joints[j]], i)
    if not degrees:
        _check_coupling(table, hand, posture, limits, columns)
    return np.clip(posture, limits[:, 0], limits[:, 1])


def _check_coupling(table: _Table, hand: HandSpec, posture: np.ndarray, limits: np.ndarray,
                    columns: dict[str, str]) -> None:
    """Warn where a ``coupled`` joint does not follow its driver (``J0 = ratio * J1``, or that clamped to
    J0's range, within :data:`COUPLING_TOLERANCE`): the one value check that can catch swapped headers."""
    for name, c in dict(hand.coupled).items():
        j, d = hand.joint_index(name), hand.joint_index(c["driver"])
        follows = c["ratio"] * posture[:, d]
        off = np.minimum(np.abs(posture[:, j] - follows), np.abs(posture[:, j] - np.clip(follows, *limits[j])))
        wrong = off > COUPLING_TOLERANCE  # NaN (an unreadable cell, already reported) compares False
        if wrong.any():
            warnings.warn(f"{table.path}: column {columns[name]!r} does not follow {columns[c['driver']]!r} "
                          f"({name} = {c['ratio']:g} x {c['driver']} in hand {hand.name!r}) in {int(wrong.sum())} of "
                          f"{len(wrong)} grasps (up to {float(np.nanmax(off)):.3g} rad off): check the column names "
                          "(swapped headers cannot be detected otherwise) and the joint order", stacklevel=4)


def _match_columns(table: _Table, hand: HandSpec) -> dict[str, str]:
    """Joint -> the file's column for it; fails on missing, duplicated or unknown columns."""
    aliases = _joint_aliases(hand)
    known = set(LABEL_COLUMNS) | set(OPTIONAL_COLUMNS)
    unknown = [c for c in table.columns if c not in aliases and c not in known]
    if unknown:
        table.note(f"unknown columns {unknown}; expected the joints of hand {hand.name!r} "
                   f"({', '.join(j.split(':', 1)[-1] for j in hand.joints)}, optionally "
                   f"prefixed as in {hand.joints[0]!r}) and {', '.join(LABEL_COLUMNS + OPTIONAL_COLUMNS)}")
    columns: dict[str, str] = {}
    for c in table.columns:
        if c in aliases:
            joint = aliases[c]
            if joint in columns:
                raise table.error(f"joint {joint!r} given twice, as {columns[joint]!r} and {c!r}")
            columns[joint] = c
    missing = [j for j in hand.joints if j not in columns] + [c for c in LABEL_COLUMNS if c not in table.columns]
    if missing:
        table.note(f"missing columns {missing}")
    table.check()
    return columns


def load_grasps(path: str | Path, hand: HandSpec, *, angle_unit: str = "rad", clip: bool = False) -> TensorDict:
    """Read a CSV or NPZ grasp file (schema in this module's docstring) as a schema TensorDict."""
    path = Path(path)
    if angle_unit not in ANGLE_UNITS:
        raise ValueError(f"angle_unit must be one of {ANGLE_UNITS}, got {angle_unit!r}")
    readers = {".csv": _read_csv, ".npz": _read_npz}
    if path.suffix.lower() not in readers:
        raise DatasetError(f"{path}: unsupported file type {path.suffix!r}; use .csv or .npz")
    if path.stat().st_size == 0:
        raise DatasetError(f"{path}: empty file")
    table = readers[path.suffix.lower()](path)
    columns = _match_columns(table, hand)
    if table.n_rows == 0:
        raise DatasetError(f"{path}: no grasps (header or arrays only)")
    values = {  # every value checked before any is used: all problems in one error
        S.POSTURE: torch.as_tensor(_posture(table, hand, columns, angle_unit, clip)).float(),
        S.GRASP_TYPE: torch.eye(len(hand.grasp_type_names))[_labels(table, S.GRASP_TYPE, hand.grasp_type_names)],
        S.OBJECT_SHAPE: torch.eye(len(S.OBJECT_SHAPES))[_labels(table, S.OBJECT_SHAPE, S.OBJECT_SHAPES)],
        S.OBJECT_SIZE: torch.as_tensor(_object_size(table), dtype=torch.float32),
    }
    for key in OPTIONAL_COLUMNS:
        if key in table.columns:
            sizes = _numbers(table, key)
            _reject(table, key, sizes, (sizes < 0) | (sizes >= 1), "outside [0, 1) m; sizes are in metres")
            values[key] = torch.as_tensor(sizes, dtype=torch.float32)
    table.check()
    td = TensorDict(values, batch_size=[table.n_rows])
    if S.GRASP_SIZE not in td.keys():
        with torch.no_grad():  # from the stored float32 posture, so it matches a recomputation from the dataset
            td[S.GRASP_SIZE] = HandKinematics(hand).grasp_size(td[S.POSTURE].double()).float()
    check_tensors(td, hand.n_joints, path, n_grasp_types=len(hand.grasp_type_names))
    return td


def write_grasps_csv(td: TensorDictBase, path: str | Path, hand: HandSpec, angle_unit: str = "rad") -> Path:
    """Write ``td``'s posture (in ``hand``'s joint order) and labels in the format :func:`load_grasps`
    reads: full joint names, label names, sizes in metres; other keys are dropped. Values round-trip exactly."""
    path = Path(path)
    if angle_unit not in ANGLE_UNITS:
        raise ValueError(f"angle_unit must be one of {ANGLE_UNITS}, got {angle_unit!r}")
    check_tensors(td, hand.n_joints, f"grasps to write to {path}", n_grasp_types=len(hand.grasp_type_names))
    path.parent.mkdir(parents=True, exist_ok=True)
    posture = td[S.POSTURE].double().numpy() * (180 / math.pi if angle_unit == "deg" else 1.0)
    optional = [k for k in OPTIONAL_COLUMNS if k in td.keys()]
    columns = [
        *posture.T.tolist(),
        S.decode(td[S.GRASP_TYPE], hand.grasp_type_names),
        [S.OBJECT_SHAPES[i] for i in td[S.OBJECT_SHAPE].argmax(-1).tolist()],
        *(td[k].double().tolist() for k in (S.OBJECT_SIZE, *optional)),
    ]
    tmp = path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex}")
    try:
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow([*hand.joints, S.GRASP_TYPE, S.OBJECT_SHAPE, S.OBJECT_SIZE, *optional])
            writer.writerows(zip(*columns))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def load_dataset_config(data: Any, hand: HandSpec) -> tuple[TensorDict, dict[str, Any]]:
    """The grasps named by a ``data`` config (``conf/data/default.yaml``: ``path``, ``angle_unit``,
    ``clip``, ``verified_only``) and their manifest. ``path`` is a dataset dir, a ``.csv`` or ``.npz``
    grasp file, or null for the bundled dataset of ``hand``. A grasp file gets a manifest naming it
    (hand, joints, source file, fingerprint). A path that is missing or unreadable raises
    :class:`DatasetError` / :class:`FileNotFoundError` with a one-line message naming it."""
    path = data.get("path") if data is not None else None
    path = Path(path).expanduser() if path else bundled_dataset_path(hand.name)
    if not path.exists():
        raise FileNotFoundError(f"data.path={path}: no such file or directory")
    if path.is_dir():
        td, manifest = load_dataset(path, hand)
    else:
        td = load_grasps(path, hand, angle_unit=data.get("angle_unit", "rad"), clip=bool(data.get("clip", False)))
        manifest = {"hand": hand.name, "joints": list(hand.joints), "objects": [], "grasp_types": list(hand.grasp_type_names), "source": str(path.resolve()),
                    "angle_unit": data.get("angle_unit", "rad"), "counts": {"grasps": len(td)},
                    "fingerprint": dataset_fingerprint(td)}
    if (data is None or data.get("verified_only", True)) and S.VERIFIED in td.keys():
        td = td[td[S.VERIFIED]]
    return td, manifest
