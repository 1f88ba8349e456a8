"""Tables 5.2, 5.3 and 5.5 (success % per object shape and on average) from sampler runs.

:func:`thesis_parts` (``report=thesis``): every method and the heuristic under one protocol, per
training seed, verdicts by :mod:`tensorsyn.stats`. :func:`write_report` (``report=sampler``): the
older per-run tables of one multirun, as below.

Every run dir below ``sweep_dir`` with a ``metrics.json`` written by ``launchers/sampler.py`` is one
row. The thesis' numbers stand beside ours, and each table says whether the thesis' ordering holds.
Runs trained on different amounts of generated data (``per_cell``: generated grasps per object and
grasp type; ``scale=default|medium|paper``) can share a sweep dir (or sit in sub-folders of it):
the tables come once per data size, and a curve of success against data size shows every model
at whatever sizes exist.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tensorsyn.plotting import save_figure
from tensorsyn.results_page import Departure, PagePart
from tensorsyn.runs import atomic_write_text, finished_runs, read_metrics, skipped_note
from tensorsyn.stats import NOT_ANSWERABLE, Verdict, judge_seeds, not_answerable, t_interval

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


def _runs(sweep_dir: Path) -> tuple[dict[int, dict[str, dict]], str]:
    """{per_cell: {"<sampler>/<head>": metrics}} (0 = data size unknown), and the note naming the
    skipped runs."""
    ok, skipped = finished_runs(sweep_dir, "metrics.json")
    runs: dict[int, dict[str, dict]] = {}
    for run_dir in ok:
        m = read_metrics(run_dir)
        if "success" in m and "sampler" in m:
            group = runs.setdefault(_per_cell(m), {})
            key = f"{m['sampler']}/{m['rotation_head']}"
            if key in group:
                log.warning("two runs of %s with %d per cell: keeping %s", key, _per_cell(m), run_dir)
            group[key] = m
    return dict(sorted(runs.items())), skipped_note(skipped, sweep_dir, log)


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
    groups, skipped = _runs(sweep_dir)
    if not groups:
        raise FileNotFoundError(f"{sweep_dir}: no sampler runs (metrics.json from launchers/sampler.py)"
                                f"{'. ' + skipped if skipped else ''}")
    out: dict[str, Path] = {}
    parts = [f"{skipped}\n"] if skipped else []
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
    ax.legend(fontsize=7, ncol=2, title="model", title_fontsize=7)
    ax.set_title("Success of each model against training-data size (95% intervals)", fontsize=9)
    return save_figure(fig, path, dpi=110)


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
    ax.bar(range(len(runs)), values[:-1], color="tab:blue", label="sampler run")
    ax.bar([len(runs)], values[-1:], color="tab:grey", label="opposition heuristic")
    ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=8)
    ax.set(xlabel="sampler / rotation head", ylabel="successful grasps (%)", ylim=(0, 100))
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    per_cell = _per_cell(next(iter(runs.values())))
    data = f"\n(trained on {per_cell} generated grasps per object x grasp type)" if per_cell else ""
    ax.set_title(f"Grasp success in physics of each sampler and the opposition heuristic{data}", fontsize=9)
    return save_figure(fig, path, dpi=110)


# ---- the thesis page (launchers/report.py report=thesis): one protocol, training seeds, verdicts ----------

COMMAND = "bash tests/benchmarks/chapter5_thesis.sh outputs/thesis/chapter5   # SEEDS=0,1,2; parts main | spin | variants"
NAMES = {"model1/vmf": "Model 1", "model2/vmf": "Model 2", "model3/vmf": "Model 3 (vMF) = Variant 1",
         "model3/nn": "Model 3 with NN head", **{f"variant{v}/vmf": f"Variant {v}" for v in range(2, 8)}}
HEURISTIC = "Heuristic"


@dataclass
class _Cell:
    """One method on one data config: per training seed, its success table under each offset rule."""

    by_rule: dict = field(default_factory=dict)     # {rule: {seed: table}}
    rotation: dict = field(default_factory=dict)    # {seed: rotation_stage diagnosis}
    offsets: dict = field(default_factory=dict)     # {seed: data offsets per grasp type}


def _rule(m: dict) -> str:
    r = m.get("test_offsets", "thesis")
    return r if isinstance(r, str) else "constants " + ", ".join(f"{k} {100 * v:+.2f} cm" for k, v in sorted(r.items()))


def _collect(sweep_dir: Path) -> tuple[dict, dict, list]:
    """({(spin, per_cell): {method: _Cell}}, {(spin, per_cell): {seed: heuristic table}}, [metrics]) of the
    sampler runs below ``sweep_dir`` with a training ``seed`` (launchers/sampler.py)."""
    cells: dict = {}
    heuristic: dict = {}
    ok, skipped = finished_runs(sweep_dir, "metrics.json")
    skipped_note(skipped, sweep_dir, log)
    runs = []
    for run_dir in ok:
        m = read_metrics(run_dir)
        if "success" not in m or "sampler" not in m or m.get("seed") is None:
            continue
        runs.append(m)
        data = (m.get("spin", "random"), _per_cell(m))
        cell = cells.setdefault(data, {}).setdefault(f"{m['sampler']}/{m['rotation_head']}", _Cell())
        seed = int(m["seed"])
        for rule, table in [(_rule(m), m["success"]), *m.get("offset_variants", {}).items()]:
            cell.by_rule.setdefault(rule, {})[seed] = table
        if m.get("rotation_stage"):
            cell.rotation[seed] = m["rotation_stage"]
        cell.offsets[seed] = m.get("data_offsets", {})
        if "fit_filter" in m.get("heuristic", {}):  # the heuristic on the same draws (not the generated data)
            heuristic.setdefault(data, {})[seed] = m["heuristic"]
    return cells, heuristic, runs


def _filtered(table: dict) -> float:
    f = (table.get("fit_filter") or {}).get("success")
    return f["average"] if f else float("nan")


def _ci(values) -> str:
    mean, lo, hi = t_interval(values)
    if not values:
        return "-"
    interval = f" [{lo:.1f}, {hi:.1f}]" if np.isfinite(lo) else ""
    return f"{mean:.1f}{interval}"


def _paired(a: dict, b: dict) -> tuple[list, list, list]:
    seeds = sorted(set(a) & set(b))
    return seeds, [a[s] for s in seeds], [b[s] for s in seeds]


def _avg(by_seed: dict, value=lambda t: t["average"]) -> dict:
    return {s: value(t) for s, t in by_seed.items()}


def _protocol_table(methods: dict, heuristic: dict, rule: str) -> str:
    """Success % (mean over training seeds, 95% t interval) of every method on every draw, and with the
    fit filter, under one offset rule; the heuristic on the same draws."""
    lines = [f"| method | seeds | success %, every draw | with the fit filter (success among placeable draws) | "
             f"placeable share % | per shape: {' / '.join(SHAPES)} | thesis |", "|---|---|---|---|---|---|---|"]
    rows = [(HEURISTIC, heuristic, THESIS["table_5_2"]["heuristic"])]
    thesis = {"model1/vmf": THESIS["table_5_2"]["model1"], "model2/vmf": THESIS["table_5_2"]["model2"],
              "model3/vmf": THESIS["table_5_2"]["model3"], "model3/nn": THESIS["table_5_3"]["model3/nn"],
              **{f"variant{v}/vmf": THESIS["table_5_5"][f"variant{v}"] for v in range(2, 8)}}
    rows += [(NAMES.get(k, k), c.by_rule.get(rule, {}), thesis.get(k)) for k, c in _ordered(methods)]
    for name, by_seed, ref in rows:
        if not by_seed:
            continue
        tables = [by_seed[s] for s in sorted(by_seed)]
        shapes = " / ".join(_ci([t["per_shape"][sh] for t in tables if sh in t["per_shape"]]) for sh in SHAPES)
        share = [100 * t["fit_filter"]["placeable_share"] for t in tables if "fit_filter" in t]
        lines.append(f"| {name} | {len(tables)} (n {tables[0]['n']} draws each) | **{_ci([t['average'] for t in tables])}** | "
                     f"{_ci([_filtered(t) for t in tables])} | {_ci(share)} | {shapes} | "
                     f"{'-' if ref is None else f'{ref:.2f}'} |")
    return "\n".join(lines)


def _ordered(methods: dict):
    order = list(NAMES)
    return sorted(methods.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order))


def _offsets_table(methods: dict) -> str:
    lines = ["| method | seeds | data offsets (default) | thesis' constants | thesis - data (paired by seed) |",
             "|---|---|---|---|---|"]
    for key, c in _ordered(methods):
        data, thesis = _avg(c.by_rule.get("data", {})), _avg(c.by_rule.get("thesis", {}))
        if not data and not thesis:
            continue
        seeds, t, d = _paired(thesis, data)
        diff = _ci(list(np.subtract(t, d))) if seeds else "-"
        lines.append(f"| {NAMES.get(key, key)} | {len(seeds) or max(len(data), len(thesis))} | {_ci(list(data.values()))} | "
                     f"{_ci(list(thesis.values()))} | {diff} |")
    return "\n".join(lines)


def _data_offsets_table(methods: dict) -> str:
    """The per-type offsets the data gives (cm, median over the held training grasps), one training seed's
    data (every seed trains on the same data)."""
    offsets = next((o for c in methods.values() for o in c.offsets.values() if o), {})
    if not offsets:
        return "no data offsets recorded"
    lines = ["| grasp type | Gs - s (cm) | Os - s (cm) |", "|---|---|---|",
             *(f"| {t} | {100 * v['grasp_size']:+.2f} | {100 * v['object_grasp_size']:+.2f} |" for t, v in offsets.items()),
             f"| thesis' constants | {100 * -0.005:+.2f} | {100 * 0.01:+.2f} |"]
    return "\n".join(lines)


def _rotation_table(cells: dict) -> str:
    lines = ["| data (spin) | method | seeds | KL per latent dim (nats) | rotation moved by a new z (deg) | "
             "by z + 1 per dim (deg) | vMF kappa (median) | vMF sample from its mean (deg) |",
             "|---|---|---|---|---|---|---|---|"]
    for (spin, per_cell), methods in cells.items():
        for key, c in _ordered(methods):
            if not c.rotation:
                continue
            d = list(c.rotation.values())
            kl = np.mean([x["kl_per_dim"] for x in d], axis=0)
            per_dim = np.mean([x["latent_move_per_dim_deg"] for x in d], axis=0)
            kappa = [x["kappa"]["median"] for x in d if "kappa" in x]
            spread = [x["sample_spread_deg"] for x in d if "sample_spread_deg" in x]
            lines.append(f"| {spin}, {per_cell}/cell | {NAMES.get(key, key)} | {len(d)} | {' / '.join(f'{v:.2f}' for v in kl)} | "
                         f"{_ci([x['latent_move_deg'] for x in d])} | {' / '.join(f'{v:.0f}' for v in per_dim)} | "
                         f"{_ci(kappa) if kappa else '-'} | {_ci(spread) if spread else '-'} |")
    return "\n".join(lines)


def _claims(methods: dict, heuristic: dict, rule: str, label: str) -> list[Verdict]:
    """The thesis' claims of Tables 5.2, 5.3 and 5.5, judged on per-seed success (paired by seed)."""
    avg = {k: _avg(c.by_rule.get(rule, {})) for k, c in methods.items()}
    h = _avg(heuristic)
    out = []

    def claim(text, better, worse, a, b):
        seeds, x, y = _paired(a, b)
        if not seeds:
            out.append(not_answerable(text + label, f"no runs of {better if not a else worse} here; run {COMMAND}"))
        else:
            out.append(judge_seeds(text + label, x, y, unit="training seeds (success % points, same draws)"))

    for k in ("model1", "model2", "model3"):
        claim(f"Table 5.2: {NAMES[k + '/vmf']} beats the heuristic", k, HEURISTIC, avg.get(f"{k}/vmf", {}), h)
    claim("Table 5.2: Model 3 > Model 2", "Model 3", "Model 2", avg.get("model3/vmf", {}), avg.get("model2/vmf", {}))
    claim("Table 5.2: Model 2 > Model 1", "Model 2", "Model 1", avg.get("model2/vmf", {}), avg.get("model1/vmf", {}))
    claim("Table 5.3: vMF head > NN head", "vMF", "NN", avg.get("model3/vmf", {}), avg.get("model3/nn", {}))
    if any(k.startswith("variant") for k in avg):
        v = lambda n: avg.get("model3/vmf" if n == 1 else f"variant{n}/vmf", {})
        claim("Table 5.5: Variant 4 (no Gs for position) > Variant 1", "Variant 4", "Variant 1", v(4), v(1))
        claim("Table 5.5: no sizes lowers success (Variant 1 > Variant 5)", "Variant 1", "Variant 5", v(1), v(5))
        claim("Table 5.5: no object type lowers success (Variant 1 > Variant 7)", "Variant 1", "Variant 7", v(1), v(7))
        claim("Table 5.5: Variant 5 > Variant 7", "Variant 5", "Variant 7", v(5), v(7))
    return out


def _effect(a: dict, b: dict, unit: str = "pp") -> str:
    """'+x.x [lo, hi] pp (n seeds)' of a - b paired by seed, or "not measured"."""
    seeds, x, y = _paired(a, b)
    if not seeds:
        return "not measured"
    mean, lo, hi = t_interval(np.subtract(x, y))
    interval = f" [{lo:+.1f}, {hi:+.1f}]" if np.isfinite(lo) else ""
    return f"{mean:+.1f}{interval} {unit} (n {len(seeds)} seeds)"


def _departures(cells: dict, heuristic: dict, main: tuple) -> list[Departure]:
    methods, h = cells.get(main, {}), heuristic.get(main, {})
    m3 = methods.get("model3/vmf", _Cell()).by_rule
    nn = methods.get("model3/nn", _Cell()).by_rule
    spin = next(((k, v) for k, v in cells.items() if k[0] == "palm" and k[1] == main[1]), None)
    spin_h = heuristic.get(spin[0], {}) if spin else {}
    spin_m = spin[1] if spin else {}

    def spin_effect(key):
        if key == HEURISTIC:
            return _effect(_avg(spin_h), _avg(h))
        return _effect(_avg(spin_m.get(key, _Cell()).by_rule.get("data", {})), _avg(methods.get(key, _Cell()).by_rule.get("data", {})))

    filt = lambda by_seed: _avg(by_seed, _filtered)
    return [
        Departure("5.1.1", "every heuristic candidate is executed; the success rate counts them all",
                  "every draw executed; a draw the heuristic cannot place (side off the closing path, open hand > 2 mm "
                  "inside the object) is a failure", "fit filter column (success among placeable draws)",
                  f"heuristic {_effect(filt(h), _avg(h))}; Model 3 (vMF) {_effect(filt(m3.get('data', {})), _avg(m3.get('data', {})))}"),
        Departure("5.1.1", "(training data) heuristic candidates executed", "the generation redraws postures until the "
                  "placement fits (it makes training data, not the baseline's score)", "generation.heuristic.max_draws=1"),
        Departure("5.2.2", "g_s = s - 0.5 cm, o_s = s + 1.0 cm (its hand's tip distance relative to the side: hand-specific)",
                  "the training data's own median Gs - s, Os - s per grasp type", "sampler.test_offsets=thesis",
                  f"Model 3 (vMF) {_effect(_avg(m3.get('thesis', {})), _avg(m3.get('data', {})))}; "
                  f"NN head {_effect(_avg(nn.get('thesis', {})), _avg(nn.get('data', {})))}"),
        Departure("5.1.1", "one canonical axis along the opposition axis; the spin about it is not specified",
                  "uniform random spin", "generation.heuristic.spin=palm",
                  f"heuristic {spin_effect(HEURISTIC)}; Model 3 (vMF) {spin_effect('model3/vmf')}; NN head {spin_effect('model3/nn')}"),
        Departure("5.2.1, 5.2.3", "5,000 generated grasps per object x type; 500 sampled per cell",
                  f"{main[1]} per cell generated (scale=default), the draws per cell of eval_per_cell", "scale=medium | scale=paper"),
    ]


def thesis_parts(sweep_dir: Path) -> list[PagePart]:
    """The chapter-5 part of the thesis page: Tables 5.2, 5.3, 5.5 and the heuristic under one protocol
    (every draw, and the fit-filtered variant), both offset rules, the rotation-stage diagnosis, a
    verdict per thesis claim (paired by training seed) and the departures with their measured effects."""
    sweep_dir = Path(sweep_dir)
    cells, heuristic, runs = _collect(sweep_dir) if sweep_dir.is_dir() else ({}, {}, [])
    if not cells:
        return [PagePart("Tables 5.2, 5.3, 5.5: grasp sampling under one protocol",
                         notes=[f"No sampler runs with a training seed below `{sweep_dir}`. Fill it with: `{COMMAND}` "
                                f"(then `python launchers/report.py report=thesis sweep_dir={sweep_dir.parent}`)."])]
    main = next((k for k in sorted(cells) if k[0] == "random"), sorted(cells)[0])
    parts = []
    for data in sorted(cells, key=lambda k: (k != main, k)):
        methods, h = cells[data], heuristic.get(data, {})
        label = "" if data == main else f" (spin={data[0]})"
        tables = [(f"Success % under one protocol, the data's offsets (default){label}", _protocol_table(methods, h, "data")),
                  (f"Success % with the thesis' test-time constants (sampler.test_offsets=thesis){label}",
                   _protocol_table(methods, h, "thesis")),
                  (f"Both offset rules, paired by training seed{label}", _offsets_table(methods))]
        if data == main:
            tables.append(("The data's test-time offsets per grasp type", _data_offsets_table(methods)))
        seeds = sorted({s for c in methods.values() for r in c.by_rule.values() for s in r})
        gen = next((m["generated_data"] for m in runs if "generated_data" in m and (m.get("spin", "random"), _per_cell(m)) == data), None)
        generated = ([f"The generated training data (the generation redraws postures until a placement fits, and "
                      f"executes only those): {gen['average']:.1f}% of {gen['n']} executed grasps held; not a score "
                      f"of the heuristic."] if gen else [])
        parts.append(PagePart(
            f"Tables 5.2, 5.3, 5.5: {data[1]} generated grasps per cell, spin {data[0]}",
            tables=tables, verdicts=(_claims(methods, h, "data", label)
                                     + _claims(methods, h, "thesis", f"{label}, thesis' offsets")[:6]) if data == main
            # a variant's data holds only the models it was run for: its claims are the answerable ones
            else [v for v in _claims(methods, h, "data", label) if v.verdict != NOT_ANSWERABLE],
            departures=_departures(cells, heuristic, main) if data == main else [],
            commands=[COMMAND] if data == main else [],
            notes=[f"Training seeds {seeds}; every model and the heuristic of a seed are evaluated on the same draws "
                   f"(eval_seed); the heuristic's posture prior is trained with that seed. Intervals: 95% t over seeds. "
                   f"The heuristic's score counts the draws it cannot place as failures; its fit-filter column "
                   f"is the generation-style rate (success among the draws it can place).", *generated]))
    parts.append(PagePart("The rotation stage", tables=[("Latent use and concentration (mean over seeds)", _rotation_table(cells))],
                          notes=["KL near 0 in a dimension: the rotation stage ignores it; a rotation that a new z "
                                 "moves by little and a low kappa: the head learnt one wide distribution per condition."]))
    return parts
