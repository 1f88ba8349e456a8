"""Tables 5.2, 5.3 and 5.5 (success % per object shape and on average) from a sampler multirun.

Every run dir below ``sweep_dir`` with a ``metrics.json`` written by ``launchers/sampler.py`` is one
row. The thesis' numbers stand beside ours, and each table says whether the thesis' ordering holds.
Runs trained on different amounts of generated data (``per_cell``: generated grasps per object and
grasp type; ``scale=default|medium|paper``) can share a sweep dir (or sit in sub-folders of it):
the tables come once per data size, and a curve of success against data size shows every model
at whatever sizes exist.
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


def _per_cell(m: dict) -> int:
    """Generated grasps per object x grasp type of a run's data (older metrics: from n_generated)."""
    if "per_cell" in m:
        return int(m["per_cell"])
    cells = len(m["heuristic"].get("per_object", {})) * len(m["heuristic"].get("per_grasp_type", {}))
    return int(round(m["n_generated"] / cells)) if cells and "n_generated" in m else 0


def _runs(sweep_dir: Path) -> dict[int, dict[str, dict]]:
    """{per_cell: {"<sampler>/<head>": metrics}}; 0 = data size unknown."""
    ok, failed = finished_runs(sweep_dir, "metrics.json")
    if failed:
        log.warning("skipping %d failed sampler run(s) (run.json status is not ok): %s", len(failed),
                    ", ".join(str(p) for p in failed))
    runs: dict[int, dict[str, dict]] = {}
    for run_dir in ok:
        m = json.loads((run_dir / "metrics.json").read_text())
        if "success" in m and "sampler" in m:
            group = runs.setdefault(_per_cell(m), {})
            key = f"{m['sampler']}/{m['rotation_head']}"
            if key in group:
                log.warning("two runs of %s with %d per cell: keeping %s", key, _per_cell(m), run_dir)
            group[key] = m
    return dict(sorted(runs.items()))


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
    """Markdown tables (per data size) + a bar plot of average success per run + the data-size curve,
    written into ``sweep_dir``."""
    sweep_dir = Path(sweep_dir)
    groups = _runs(sweep_dir)
    if not groups:
        raise FileNotFoundError(f"{sweep_dir}: no sampler runs (metrics.json from launchers/sampler.py)")
    out: dict[str, Path] = {}
    parts = []
    if len(groups) > 1 or 0 not in groups:
        parts.append(_size_table(groups))
    for per_cell, runs in groups.items():
        if len(groups) > 1 or per_cell:
            parts.append(f"## Trained on {per_cell} generated grasps per object x grasp type\n" if per_cell
                         else "## Data size unknown\n")
        parts.append(_tables(runs))
    out["tables"] = atomic_write_text(sweep_dir / "sampler_tables.md", "\n".join(parts))
    largest = groups[max(groups)]
    out["success_plot"] = _plot(largest, _heuristic(largest), sweep_dir / "sampler_success.png")
    if len(groups) > 1 or 0 not in groups:
        out["size_curve"] = _size_plot(groups, sweep_dir / "sampler_success_vs_data_size.png")
    return out


def _heuristic(runs: dict) -> dict:
    return next(iter(runs.values()))["heuristic"]


def _tables(runs: dict) -> str:
    """Tables 5.2, 5.3, 5.5 and the per-object and per-type tables of one data size."""
    heuristic = _heuristic(runs)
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
    parts.append(_per_key(runs, heuristic, "per_grasp_type", "grasp type"))
    parts.append(_covered(runs))
    return "\n".join(parts)


def _covered(runs: dict) -> str:
    """Success on all requested sides against the sides the cell's training data covers."""
    rows = [(n, m["success"]) for n, m in runs.items() if m["success"].get("covered_sides")]
    if not rows:
        return ""
    lines = ["### Success % on the sides the training data covers", "",
             "| model | all requested sides | covered sides | share of requests covered |", "|---|---|---|---|"]
    for name, t in rows:
        c = t["covered_sides"]
        lines.append(f"| {name} | {t['average']:.1f} ± {ci95(t):.1f} | {c['average']:.1f} ± {ci95(c):.1f} | "
                     f"{100 * t['covered_share']:.0f}% |")
    return "\n".join(lines + [""])


def _size_table(groups: dict[int, dict[str, dict]]) -> str:
    """Average success ± 95% interval of every model (and the heuristic) at each data size."""
    sizes = list(groups)
    names = list(dict.fromkeys(n for runs in groups.values() for n in runs))
    lines = ["### Success % against training-data size (generated grasps per object x grasp type)", "",
             "| model | " + " | ".join(f"{n} per cell" for n in sizes) + " |", "|---|" + "---|" * len(sizes)]
    cell = lambda t: f"{t['average']:.1f} ± {ci95(t):.1f} (n {t['n']})" if t else "-"
    for name in names:
        lines.append(f"| {name} | " + " | ".join(cell(groups[s].get(name, {}).get("success")) for s in sizes) + " |")
    lines.append("| heuristic (the data itself) | " + " | ".join(cell(_heuristic(groups[s])) for s in sizes) + " |")
    return "\n".join(lines + [""])


def _size_plot(groups: dict[int, dict[str, dict]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(n for runs in groups.values() for n in runs))
    fig, ax = plt.subplots(figsize=(6, 4))
    series = [(n, [(s, runs[n]["success"]) for s, runs in groups.items() if n in runs]) for n in names]
    series.append(("heuristic", [(s, _heuristic(runs)) for s, runs in groups.items()]))
    for name, points in series:
        x = [max(s, 1) for s, _ in points]
        ax.errorbar(x, [t["average"] for _, t in points], yerr=[ci95(t) for _, t in points], marker="o",
                    capsize=3, label=name, color="black" if name == "heuristic" else None,
                    linestyle="--" if name == "heuristic" else "-")
    ax.set_xscale("log")
    ax.minorticks_off()
    ax.set_xticks([max(s, 1) for s in groups], [str(s) for s in groups])
    ax.set_xlabel("generated grasps per object x grasp type")
    ax.set_ylabel("successful sampled grasps (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Success against training-data size (95% intervals)", fontsize=9)
    fig.tight_layout()
    out = atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return out


def _per_object(runs: dict, heuristic: dict) -> str:
    """Success % per object (the thesis' 9 object types) for the heuristic and every run."""
    return _per_key(runs, heuristic, "per_object", "object")


def _per_key(runs: dict, heuristic: dict, key: str, label: str) -> str:
    """Success % per object or per grasp type (``key``) for the heuristic and every run."""
    names = list(runs)
    lines = [f"### Success % per {label}", "", f"| {label} | heuristic | " + " | ".join(names) + " |",
             "|---|" + "---|" * (len(names) + 1)]
    for row, value in heuristic.get(key, {}).items():
        cells = [f"{runs[n]['success'].get(key, {}).get(row, float('nan')):.1f}" for n in names]
        lines.append(f"| {row} | {value:.1f} | " + " | ".join(cells) + " |")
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
