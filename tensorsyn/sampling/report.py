"""Tables 5.2, 5.3 and 5.5 (success % per object shape and on average) from a sampler multirun.

Every run dir below ``sweep_dir`` with a ``metrics.json`` written by ``launchers/sampler.py`` is one
row. The thesis' numbers stand beside ours, and each table says whether the thesis' ordering holds.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

from tensorsyn.runs import atomic_write, atomic_write_text, finished_runs

THESIS = {
    "table_5_2": {"model1": 76.89, "model2": 79.41, "model3": 90.90, "heuristic": 58.10},
    "table_5_3": {"model3/nn": 86.57, "model3/vmf": 90.90},
    "table_5_5": {"variant1": 90.90, "variant2": 90.57, "variant3": 90.36, "variant4": 91.54, "variant5": 81.68,
                  "variant6": 90.78, "variant7": 71.77},
}
SHAPES = ("box", "cylinder", "sphere")
log = logging.getLogger(__name__)


def _runs(sweep_dir: Path) -> dict[str, dict]:
    ok, failed = finished_runs(sweep_dir, "metrics.json")
    if failed:
        log.warning("skipping %d failed sampler run(s) (run.json status is not ok): %s", len(failed),
                    ", ".join(str(p) for p in failed))
    runs = {}
    for run_dir in ok:
        m = json.loads((run_dir / "metrics.json").read_text())
        if "success" in m and "sampler" in m:
            runs[f"{m['sampler']}/{m['rotation_head']}"] = m
    return runs


def ci95(table: dict) -> float:
    """Half width (percentage points) of the normal-approximation 95% interval of the average."""
    p = table["average"] / 100
    return 196 * math.sqrt(max(p * (1 - p), 1e-12) / max(table["n"], 1))


def _row(name: str, table: dict, thesis: float | None) -> str:
    cells = [f"{table['per_shape'].get(s, float('nan')):.1f}" for s in SHAPES]
    ref = f"{thesis:.2f}" if thesis is not None else "-"
    return (f"| {name} | " + " | ".join(cells) + f" | **{table['average']:.1f}** ± {ci95(table):.1f} | "
            f"{table['n']} | {ref} |")


def compare(a: str, ta: dict, b: str, tb: dict) -> str:
    """'a > b: holds / does NOT hold (difference ± its 95% interval, resolved or not)'."""
    diff = ta["average"] - tb["average"]
    half = math.hypot(ci95(ta), ci95(tb))
    verdict = "holds" if diff > 0 else "does NOT hold"
    resolved = "resolved" if abs(diff) > half else "not resolved at this sample size"
    return f"{a} > {b}: {verdict} here ({diff:+.1f} ± {half:.1f} pp, {resolved})"


def _table(title: str, rows: list[tuple[str, dict, float | None]], checks: list[str]) -> str:
    head = ["| model | " + " | ".join(SHAPES) + " | average ± 95% CI | grasps | thesis average |",
            "|---|" + "---|" * (len(SHAPES) + 3)]
    checks = checks or ["not enough runs to check the thesis' ordering"]
    return "\n".join([f"### {title}", "", *head, *(_row(*r) for r in rows), "", "Thesis orderings:",
                      *(f"- {c}" for c in checks), ""])


def _avg(runs, key):
    return runs[key]["success"]["average"] if key in runs else None


def write_report(sweep_dir: Path, **_) -> dict[str, Path]:
    """Markdown tables + a bar plot of average success per run, written into ``sweep_dir``."""
    sweep_dir = Path(sweep_dir)
    runs = _runs(sweep_dir)
    if not runs:
        raise FileNotFoundError(f"{sweep_dir}: no sampler runs (metrics.json from launchers/sampler.py)")
    heuristic = next(iter(runs.values()))["heuristic"]
    out: dict[str, Path] = {}
    parts = []
    # Table 5.2: models 1-3 (vMF head) and the heuristic.
    models = {f"Model {k[-1]}": runs[f"{k}/vmf"]["success"] for k in ("model1", "model2", "model3") if f"{k}/vmf" in runs}
    rows = [(name, table, THESIS["table_5_2"][f"model{name[-1]}"]) for name, table in models.items()]
    rows.append(("Heuristic", heuristic, THESIS["table_5_2"]["heuristic"]))
    chain = [*sorted(models, reverse=True), "Heuristic"]
    tables = {**models, "Heuristic": heuristic}
    checks = []
    if len(models) == 3:
        checks = [compare(a, tables[a], b, tables[b]) for a, b in zip(chain, chain[1:])]
        checks.append(compare("Model 3", models["Model 3"], "Model 1", models["Model 1"]))
    parts.append(_table("Table 5.2: grasp models (success %)", rows, checks))
    # Table 5.3: rotation head.
    heads = {h: runs[f"model3/{h}"]["success"] for h in ("nn", "vmf") if f"model3/{h}" in runs}
    rows = [(f"Model with {'NN' if h == 'nn' else 'vMF'}", t, THESIS["table_5_3"][f"model3/{h}"]) for h, t in heads.items()]
    checks = [compare("vMF", heads["vmf"], "NN", heads["nn"])] if len(heads) == 2 else []
    parts.append(_table("Table 5.3: rotation head (success %)", rows, checks))
    # Table 5.5: conditioning variants (variant 1 = Model 3).
    variants = {}
    for v in range(1, 8):
        key = "model3/vmf" if v == 1 and "variant1/vmf" not in runs else f"variant{v}/vmf"
        if key in runs:
            variants[v] = runs[key]["success"]
    rows = [(f"Variant {v}", t, THESIS["table_5_5"][f"variant{v}"]) for v, t in variants.items()]
    checks = []
    if len(variants) == 7:
        avg = {v: t["average"] for v, t in variants.items()}
        best, worst = max(avg, key=avg.get), min(avg, key=avg.get)
        checks = [f"variant 4 best: {'holds' if best == 4 else f'does NOT hold (best: variant {best})'}",
                  f"variant 7 (no object type) worst: {'holds' if worst == 7 else f'does NOT hold (worst: variant {worst})'}",
                  compare("Variant 1", variants[1], "Variant 7", variants[7]),
                  compare("Variant 1", variants[1], "Variant 5 (no sizes)", variants[5]),
                  compare("Variant 4", variants[4], "Variant 1", variants[1])]
    parts.append(_table("Table 5.5: conditioning variants (success %)", rows, checks))
    parts.append(_per_object(runs, heuristic))
    out["tables"] = atomic_write_text(sweep_dir / "sampler_tables.md", "\n".join(parts))
    out["success_plot"] = _plot(runs, heuristic, sweep_dir / "sampler_success.png")
    return out


def _per_object(runs: dict, heuristic: dict) -> str:
    """Success % per object (the thesis' 9 object types) for the heuristic and every run."""
    names = list(runs)
    lines = ["### Success % per object", "", "| object | heuristic | " + " | ".join(names) + " |",
             "|---|" + "---|" * (len(names) + 1)]
    for obj, value in heuristic["per_object"].items():
        cells = [f"{runs[n]['success']['per_object'].get(obj, float('nan')):.1f}" for n in names]
        lines.append(f"| {obj} | {value:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines + [""])


def _plot(runs: dict, heuristic: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [*runs, "heuristic"]
    values = [m["success"]["average"] for m in runs.values()] + [heuristic["average"]]
    fig, ax = plt.subplots(figsize=(max(5, 0.7 * len(names)), 3.5))
    ax.bar(range(len(names)), values, color=["tab:blue"] * len(runs) + ["tab:grey"])
    ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("successful grasps (%)")
    ax.set_ylim(0, 100)
    ax.set_title("Grasp success of each sampler in physics, against the opposition heuristic", fontsize=9)
    fig.tight_layout()
    out = atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return out
