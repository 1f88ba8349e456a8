"""The synthesizer's yield per grasp type x object x side, and which check rejected the tries.

Every IK try of a cell is counted once: IK-feasible (within all of the IK tolerances), or rejected
by each IK check it failed (``tensorsyn.data.grasp_ik.IK_CHECKS``); every try simulated in physics is
verified or rejected by each physics check it failed (``tensorsyn.data.verify.VERIFY_CHECKS``). A try
can fail several checks, so a cell's rejections can sum to more than its rejected tries. A grasp type
without a verified grasp is reported with the check that rejected most of its tries, so a new hand's
user knows which tolerance (or which part of the hand config) to look at.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tensorsyn.data.grasp_ik import IK_CHECKS, IKConfig
from tensorsyn.data.verify import VERIFY_CHECKS, VerifyConfig
from tensorsyn.runs import atomic_write_text

CHECKS = (*IK_CHECKS, *VERIFY_CHECKS)  # IK first: the order rejections are listed and ties resolved in
_FIELDS = ("tried", "ik_feasible", "simulated", "candidates", "verified")


@dataclass
class CellYield:
    """One cell's counts: IK tries, tries within the IK tolerances, tries simulated in physics, dataset
    rows (candidates) and verified grasps; ``rejected``: check -> tries it rejected."""

    grasp_type: str
    object: str
    side: str
    tried: int
    ik_feasible: int
    simulated: int
    candidates: int
    verified: int
    rejected: dict[str, int]


def count_cell_yields(cells: list[tuple[str, str, str]], row_cell: np.ndarray, ik_checks: np.ndarray,
                      simulated: np.ndarray, physics_checks: np.ndarray, dataset_cell: np.ndarray,
                      dataset_verified: np.ndarray) -> list[CellYield]:
    """Per cell (type, object, side) from per-try arrays: the try's cell index [R], its IK checks
    [R, len(IK_CHECKS)], whether it was simulated [R] and its physics checks [R, len(VERIFY_CHECKS)]
    (read only where simulated); and per dataset row its cell [N] and verdict [N]."""
    failed = np.concatenate([~ik_checks, ~physics_checks & simulated[:, None]], axis=1)
    out = []
    for c, (grasp_type, obj, side) in enumerate(cells):
        mine, rows = row_cell == c, dataset_cell == c
        out.append(CellYield(grasp_type, obj, side, int(mine.sum()), int(ik_checks[mine].all(-1).sum()),
                             int(simulated[mine].sum()), int(rows.sum()), int(dataset_verified[rows].sum()),
                             {k: int(n) for k, n in zip(CHECKS, failed[mine].sum(0))}))
    return out


def check_bounds(ik: IKConfig, verify: VerifyConfig) -> dict[str, str]:
    """Each check with the bound a run used (``ik.tol_surface 2.000 mm``), for the report."""
    out = {}
    for check, tol in IK_CHECKS.items():
        value = getattr(ik, tol)
        out[check] = f"ik.{tol} {value}" if check in ("normal", "imbalance") else f"ik.{tol} {1000 * value:.3f} mm"
    for check, bound in VERIFY_CHECKS.items():
        value = None if bound is None else getattr(verify, bound)
        out[check] = ("both virtual fingers touch" if bound is None else
                      f"verify.{bound} null (the object's weight)" if value is None else f"verify.{bound} {value}")
    return out


def rejection_ranking(cells: list[CellYield]) -> list[tuple[str, int]]:
    """The checks that rejected any of these cells' tries, most tries first (ties: IK checks first)."""
    total = {k: sum(c.rejected[k] for c in cells) for k in CHECKS}
    return sorted(((k, n) for k, n in total.items() if n), key=lambda kn: -kn[1])  # stable: CHECKS order on ties


def dominant_rejection(cells: list[CellYield]) -> tuple[str, int] | None:
    """The check that rejected most of these cells' tries, and how many (None: nothing rejected)."""
    ranking = rejection_ranking(cells)
    return ranking[0] if ranking else None


def type_summary(cells: list[CellYield]) -> dict[str, dict]:
    """Per grasp type: summed counts, cells with a verified grasp, and (none verified) the main rejection."""
    out = {}
    for grasp_type in dict.fromkeys(c.grasp_type for c in cells):
        mine = [c for c in cells if c.grasp_type == grasp_type]
        row = {f: sum(getattr(c, f) for c in mine) for f in _FIELDS}
        row.update(cells=len(mine), cells_verified=sum(c.verified > 0 for c in mine))
        if row["verified"] == 0 and (ranking := rejection_ranking(mine)):
            row.update(main_rejection=ranking[0][0], main_rejection_tries=ranking[0][1],
                       rejections={k: n for k, n in ranking})
        out[grasp_type] = row
    return out


def format_yields(cells: list[CellYield], bounds: dict[str, str]) -> str:
    """The compact yield table (one line per cell), the per-type totals, and what rejected each type
    that has no verified grasp."""
    w = max([len(c.grasp_type) for c in cells] + [10])
    o, sd = max([len(c.object) for c in cells] + [6]), max([len(c.side) for c in cells] + [4])
    lines = ["yield per grasp type x object x side (IK tries, within the IK tolerances, dataset candidates, "
             "verified; the main rejection of a cell without a verified grasp):",
             f"  {'type':{w}s} {'object':{o}s} {'side':{sd}s}  tried    ik  cand  verif"]
    for c in cells:
        top = dominant_rejection([c]) if c.verified == 0 else None
        lines.append(f"  {c.grasp_type:{w}s} {c.object:{o}s} {c.side:{sd}s} {c.tried:6d} {c.ik_feasible:5d} {c.candidates:5d} "
                     f"{c.verified:6d}" + (f"  {top[0]} ({top[1]})" if top else ""))
    lines.append("per grasp type (cells with a verified grasp / cells):")
    for grasp_type, row in type_summary(cells).items():
        line = (f"  {grasp_type:{w}s} {row['cells_verified']:3d}/{row['cells']:<3d} tried {row['tried']:6d}, "
                f"IK-feasible {row['ik_feasible']:5d}, verified {row['verified']:5d}")
        if "main_rejection" in row:
            line += (f"; no verified grasp: {row['main_rejection']} ({bounds[row['main_rejection']]}) rejected "
                     f"{row['main_rejection_tries']} of {row['tried']} tries")
            others = list(row["rejections"].items())[1:3]
            line += "".join(f"{'; then' if i == 0 else ','} {k} {n}" for i, (k, n) in enumerate(others))
        lines.append(line)
    return "\n".join(lines)


def yield_rows(cells: list[CellYield]) -> list[dict]:
    """The cells as flat rows (the CSV's and the manifest's), one column per check."""
    return [{"grasp_type": c.grasp_type, "object": c.object, "side": c.side, **{f: getattr(c, f) for f in _FIELDS},
             **{f"rejected_{k}": c.rejected[k] for k in CHECKS}} for c in cells]


def write_yield_csv(cells: list[CellYield], path: str | Path) -> Path:
    """``yield.csv``: :func:`yield_rows`, written atomically."""
    rows, buf = yield_rows(cells), io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["grasp_type", "object", "side", *_FIELDS])
    writer.writeheader()
    writer.writerows(rows)
    return atomic_write_text(path, buf.getvalue())
