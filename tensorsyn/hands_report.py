"""``report=hands``: the cross-hand synergy benchmark's page (``docs/results/hands.md``) from the run dirs
of ``launchers/benchmark.py benchmark=hands``.

Layout read below ``sweep_dir``: ``<hand>/dataset`` (the bundled dataset, its run record names the hand
config), ``<hand>/synergy/s<seed>`` (the seven models at each latent dim), ``<hand>/regrasp/s<seed>``,
``<hand>/force``, and every step's ``benchmark_step.json`` (wall and CPU seconds). A hand or step
without finished runs is listed as missing, with the command that fills it.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from tensorsyn.benchmark import step_records
from tensorsyn.data import load_dataset, schema
from tensorsyn.regrasp.report import load_runs as load_regrasp_runs, pair_class, success_cells
from tensorsyn.results_page import Departure, PagePart, write_page
from tensorsyn.runs import finished_runs, read_json
from tensorsyn.stats import t_interval
from tensorsyn.synergy.report import MSE_HEADER, collect_metrics, table31_verdicts

COMMANDS = ["python launchers/benchmark.py benchmark=hands   # resumable; 'benchmark.axes.hand=[...]' for a subset",
            "python launchers/report.py report=hands sweep_dir=outputs/benchmarks/hands"]
MODELS = ("pca", "ae", "vae", "cvae", "bcgplvm_linear", "bcgplvm_mlp", "bcgplvm_rbf")
# Table 3.2 (thesis, iCub hand, 536 teleoperated grasps, 7 joints): (mean, std) smoothness in degrees.
THESIS_TABLE_32 = {"pca": {5: (26.0, 5.0), 15: (7.4, 1.4), 25: (4.3, 0.8)},
                   "ae": {5: (33.9, 8.9), 15: (10.8, 2.9), 25: (6.4, 1.7)},
                   "vae": {5: (29.1, 10.2), 15: (8.7, 3.2), 25: (5.1, 1.9)},
                   "cvae": {5: (21.9, 6.7), 15: (6.3, 2.0), 25: (3.7, 1.2)},
                   "bcgplvm_linear": {5: (28.2, 8.8), 15: (12.1, 6.0), 25: (7.3, 3.7)},
                   "bcgplvm_mlp": {5: (27.1, 8.3), 15: (8.9, 3.5), 25: (5.3, 2.1)},
                   "bcgplvm_rbf": {5: (46.2, 17.5), 15: (26.6, 14.5), 25: (17.1, 10.1)}}


def _cell(values: list[float], fmt: str = ".1f") -> str:
    """mean [95% t interval] over seeds (n shown when below 3); one value alone; '-' for none."""
    values = [v for v in values if v is not None and np.isfinite(v)]
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:{fmt}} (n=1)"
    mean, low, high = t_interval(values)
    return f"{mean:{fmt}} [{low:{fmt}}, {high:{fmt}}]" + (f" (n={len(values)})" if len(values) < 3 else "")


def _hands(sweep_dir: Path) -> list[str]:
    return sorted(p.name for p in sweep_dir.iterdir() if p.is_dir() and (p / "dataset").is_dir()) if sweep_dir.is_dir() else []


def yield_part(sweep_dir: Path, hands: list[str]) -> PagePart:
    """Per hand and grasp type: verified grasps of the physics-checked candidates in the hand's dataset."""
    per_hand, types = {}, []
    notes = []
    for name in hands:
        ok, _ = finished_runs(sweep_dir / name / "dataset", "metrics.json")
        if not ok:
            notes.append(f"`{name}`: no finished dataset run.")
            continue
        td, manifest = load_dataset(read_json(ok[0] / "metrics.json")["bundled"])
        type_ids = td[schema.GRASP_TYPE].argmax(-1)
        verified = td[schema.VERIFIED] if schema.VERIFIED in td.keys() else np.ones(len(td), bool)
        counts = {}
        for i, t in enumerate(manifest["grasp_types"]):
            mask = type_ids == i
            counts[t] = (int(verified[mask].sum()), int(mask.sum()))
            types += [t] if t not in types else []
        per_hand[name] = (counts, manifest.get("generator_version", "?"))
    lines = ["| grasp type | " + " | ".join(per_hand) + " |", "|---|" + "---|" * len(per_hand)]
    for t in types:
        lines.append(f"| {t} | " + " | ".join(
            (f"{c[t][0]} / {c[t][1]}" if t in c else "not a type of this hand") for c, _ in per_hand.values()) + " |")
    lines.append("| **total** | " + " | ".join(
        f"**{sum(v[0] for v in c.values())} / {sum(v[1] for v in c.values())}**" for c, _ in per_hand.values()) + " |")
    lines.append("| generator | " + " | ".join(g for _, g in per_hand.values()) + " |")
    return PagePart("Dataset yield: verified / physics-checked candidates per grasp type", commands=COMMANDS[:1],
                    tables=[("Each hand's bundled dataset", "\n".join(lines))], notes=notes)


def _synergy_rows(sweep_dir: Path, hands: list[str]) -> tuple[dict[str, list[dict]], list[str]]:
    rows, notes = {}, []
    for name in hands:
        found, skipped = collect_metrics(sweep_dir / name / "synergy") if (sweep_dir / name / "synergy").is_dir() else ([], "")
        notes += [f"`{name}`: {skipped}"] if skipped else []
        if found:
            rows[name] = found
        else:
            notes.append(f"`{name}`: no finished synergy run.")
    return rows, notes


def _by_model(rows: list[dict], dim: int, key: str) -> dict[str, list[float]]:
    out: dict[str, list[float]] = defaultdict(list)
    for r in sorted(rows, key=lambda r: r.get("seed", 0)):
        if r["latent_dim"] == dim and key in r:
            out[r["model"]].append(float(r[key]))
    return out


def _hand_model_table(rows: dict[str, list[dict]], dim: int, key: str, fmt: str = ".1f") -> str:
    hands = list(rows)
    cells = {h: _by_model(rows[h], dim, key) for h in hands}
    lines = ["| model | " + " | ".join(hands) + " |", "|---|" + "---|" * len(hands)]
    for m in MODELS:
        lines.append(f"| {m} | " + " | ".join(_cell(cells[h].get(m, []), fmt) for h in hands) + " |")
    return "\n".join(lines)


def synergy_parts(sweep_dir: Path, hands: list[str], grids=(5, 15, 25)) -> list[PagePart]:
    """Reconstruction (dims 2 and 4) and smoothness (dim 2) tables, hand x model, over the independent joints."""
    rows, notes = _synergy_rows(sweep_dir, hands)
    if not rows:
        return [PagePart("Synergy models", notes=notes, commands=COMMANDS[:1])]
    joints = ", ".join(f"{h} {max(int(r.get('n_metric_joints', 0)) for r in rs)} of "
                       f"{max(int(r.get('n_posture_entries', 0)) for r in rs)}" for h, rs in rows.items())
    dims = sorted({r["latent_dim"] for rs in rows.values() for r in rs})
    recon = [(f"Reconstruction, latent dim {d}: {MSE_HEADER}", _hand_model_table(rows, d, "reconstruction_mse_deg2"))
             for d in dims]
    recon += [(f"Reconstruction, latent dim {d}: joint RMSE (deg)", _hand_model_table(rows, d, "joint_rmse_deg", ".2f"))
              for d in dims]
    smooth = [(f"Smoothness N={n}, latent dim 2: mean joint-angle change between neighbouring grid points (deg)",
               _hand_model_table(rows, 2, f"smoothness_mean_n{n}")) for n in grids]
    head = f"Mean [95% t interval] over training seeds; metrics over each hand's independent joints ({joints})."
    return [PagePart("Synergy models: reconstruction", tables=recon, notes=[head, *notes]),
            PagePart("Synergy models: latent smoothness", tables=smooth, notes=[head])]


def table32_part(sweep_dir: Path, grids=(5, 15, 25), hand: str = "icub") -> PagePart:
    """The iCub's smoothness next to the thesis' Table 3.2, and the table's claims judged over seeds."""
    title = "The iCub next to the thesis' Table 3.2"
    rows, notes = _synergy_rows(sweep_dir, [hand])
    if hand not in rows:
        return PagePart(title, notes=notes)
    rows = rows[hand]
    means = {n: _by_model(rows, 2, f"smoothness_mean_n{n}") for n in grids}
    stds = {n: _by_model(rows, 2, f"smoothness_std_n{n}") for n in grids}
    lines = ["| model | " + " | ".join(f"ours N={n} (mean, std)" for n in grids) + " | "
             + " | ".join(f"thesis N={n}" for n in grids) + " |", "|---|" + "---|" * (2 * len(grids))]
    for m in MODELS:
        ours = [f"({np.mean(means[n][m]):.1f}, {np.mean(stds[n][m]):.1f})" if means[n].get(m) else "-" for n in grids]
        theirs = [str(THESIS_TABLE_32[m][n]) for n in grids]
        lines.append(f"| {m} | " + " | ".join(ours + theirs) + " |")
    seeds = len({r.get("seed", 0) for r in rows})
    verdicts = [v for v in table31_verdicts([r for r in rows if r["latent_dim"] == 2], grids, table="Table 3.2 (iCub)")
                if "Figure 3.5" not in v.claim]
    return PagePart(title, tables=[(f"Latent dim 2, seed means over {seeds} training seeds (deg)", "\n".join(lines))],
                    verdicts=verdicts,
                    departures=[Departure("3.2.2", "536 teleoperated grasps of the real iCub, its 7 motors",
                                          "the bundled synthetic iCub dataset, 11 URDF joints of which 7 independent "
                                          "(the 7 motors; distal joints follow)", "", "not answerable here: no teleoperated data")])


def regrasp_part(sweep_dir: Path, hands: list[str]) -> PagePart:
    """Regrasp success (% of perturbed executions), hand x variant, mean over seeds with a 95% t interval."""
    cells, notes = {}, []
    for name in hands:
        runs = load_regrasp_runs(sweep_dir / name / "regrasp") if (sweep_dir / name / "regrasp").is_dir() else {}
        if "none" not in runs:
            notes.append(f"`{name}`: no finished regrasp run.")
            continue
        cells[name] = success_cells(runs["none"])
        results = next(iter(runs["none"].values()))[0]
        types, counts = np.unique(results["grasp_type"], return_counts=True)
        same = float(np.mean(pair_class(results)[results["variant"] == 0] == 0))
        settled = float(np.mean(results["settle_held"]))
        notes.append(f"`{name}`: {len(results['grasp_type'])} grasps (" + ", ".join(f"{t} {c}" for t, c in zip(types, counts))
                     + f"), {len(results['pairs'])} ordered pairs, {100 * same:.0f}% of them within one grasp type; "
                     f"{100 * settled:.0f}% of the start grasps held through the settle (the others' executions are excluded).")
    variants = list(dict.fromkeys(v for c in cells.values() for v in c))
    lines = ["| variant | " + " | ".join(cells) + " |", "|---|" + "---|" * len(cells)]
    for v in variants:
        row = []
        for c in cells.values():
            if v not in c:
                row.append("-")
                continue
            mean, low, high, n = c[v]
            row.append(f"{mean:.1f}" + (f" [{low:.1f}, {high:.1f}]" if n > 1 else "") + (f" (n={n})" if n < 3 else ""))
        lines.append(f"| {v} | " + " | ".join(row) + " |")
    return PagePart("In-hand regrasping: success % of the perturbed executions (D(z) paths, latent dim 2)",
                    tables=[("Mean [95% t interval] over training seeds", "\n".join(lines))] if cells else [], notes=notes)


def force_part(sweep_dir: Path, hands: list[str]) -> PagePart:
    """The force smoke run per hand: episodes, invalid set-ups, samples that could not grasp, success per method."""
    lines = ["| hand | episodes | invalid | no grasp | physics errors | success per method (valid episodes) |",
             "|---|---|---|---|---|---|"]
    notes = []
    for name in hands:
        ok, failed = finished_runs(sweep_dir / name / "force", "metrics.json")
        if not ok:
            notes.append(f"`{name}`: no finished force run" + (f" ({len(failed)} failed)." if failed else "."))
            continue
        m = read_json(ok[0] / "metrics.json")
        methods = sorted({k.split("/")[0] for k in m if k.endswith("/success_rate")})
        per = ", ".join(f"{meth} {100 * m[f'{meth}/success_rate']:.0f}% of {m[f'{meth}/valid_episodes']}" for meth in methods)
        lines.append(f"| {name} | {m['episodes']} | {m['invalid']} | {m['no_grasp']} | {m['physics_errors']} | {per} |")
    return PagePart("Tactile grasp-size control: the smoke run (pick and place, one prop, one seed)",
                    tables=[("`launchers/force.py smoke=true`", "\n".join(lines))], notes=notes)


def time_part(sweep_dir: Path, hands: list[str]) -> PagePart:
    """Wall and CPU seconds per hand and step, from the benchmark's step records."""
    per: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(lambda: [0.0, 0.0]))
    steps: list[str] = []
    for rec in step_records(sweep_dir):
        hand = rec["values"].get("hand", "-")
        per[hand][rec["step"]][0] += rec["wall_seconds"]
        per[hand][rec["step"]][1] += rec["cpu_seconds"]
        steps += [rec["step"]] if rec["step"] not in steps else []
    lines = ["| hand | " + " | ".join(steps) + " | total |", "|---|" + "---|" * (len(steps) + 1)]
    for hand in [h for h in hands if h in per]:
        total = [sum(v[i] for v in per[hand].values()) for i in (0, 1)]
        lines.append(f"| {hand} | " + " | ".join(
            f"{per[hand][s][0]:.0f} / {per[hand][s][1]:.0f}" if s in per[hand] else "-" for s in steps)
                     + f" | {total[0]:.0f} / {total[1]:.0f} |")
    return PagePart("Time per hand: wall / CPU seconds (the machine the benchmark ran on)",
                    tables=[("From each step's `benchmark_step.json`", "\n".join(lines))] if per else [])


def write_report(sweep_dir: Path, out: str | Path = "docs/results/hands.md", smoothness_grids=(5, 15, 25)) -> dict[str, Path]:
    sweep_dir, grids = Path(sweep_dir), tuple(smoothness_grids)
    hands = _hands(sweep_dir)
    if not hands:
        raise FileNotFoundError(f"{sweep_dir}: no <hand>/dataset run dir; run `{COMMANDS[0]}` first")
    parts = [time_part(sweep_dir, hands), yield_part(sweep_dir, hands), *synergy_parts(sweep_dir, hands, grids),
             table32_part(sweep_dir, grids), regrasp_part(sweep_dir, hands), force_part(sweep_dir, hands)]
    intro = (f"The seven synergy models of chapter 3 on every shipped hand ({', '.join(hands)}), each trained on the "
             "hand's bundled synthetic dataset (IK + MuJoCo-verified precision grasps), with the regrasp joint "
             "baseline and a tactile-control smoke run.")
    page = write_page(Path(out), "Synergies across hands", intro, parts, command="launchers/report.py report=hands")
    return {"hands": page}
