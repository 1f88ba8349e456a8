"""Aggregate the metrics of a synergy sweep into the thesis' table and figure layouts."""

from __future__ import annotations

import json
import logging
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tensorsyn.plotting import save_figure  # noqa: E402
from tensorsyn.runs import atomic_write_text, finished_runs, read_metrics, skipped_note  # noqa: E402

log = logging.getLogger(__name__)


MSE_HEADER = "reconstruction MSE (deg^2: squared joint errors summed over the joints, mean over grasps)"
DEFAULT_JOINTS = "independent"  # conf/evaluation/chapter3.yaml evaluation.joints


def joint_set(row: dict) -> str:
    """The joint set a run's metrics were taken over (``evaluation.joints``); runs from before the
    field existed summed over the whole posture vector."""
    return str(row.get("joints", "all"))


def by_joint_set(rows: list[dict]) -> dict[str, list[dict]]:
    """joint set -> its runs, the default set first: a table never mixes metrics over different joints."""
    out: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        out[joint_set(r)].append(r)
    return dict(sorted(out.items(), key=lambda kv: kv[0] != DEFAULT_JOINTS))


def collect_metrics(sweep_dir: Path) -> tuple[list[dict], str]:
    """Every finished run's ``metrics.json`` below ``sweep_dir``, and the note naming the runs skipped
    and why (killed, failed, no metrics; also logged)."""
    ok, skipped = finished_runs(sweep_dir, "metrics.json")
    return [read_metrics(p) for p in ok], skipped_note(skipped, sweep_dir, log)


def _by_point(rows: list[dict], key: str) -> dict[tuple[str, int], list[float]]:
    """(model, latent dim) -> ``key`` of every seed's run (runs without a ``seed`` field count as seed 0)."""
    out: dict[tuple[str, int], list[float]] = defaultdict(list)
    for r in sorted(rows, key=lambda r: r.get("seed", 0)):
        out[r["model"], r["latent_dim"]].append(float(r[key]))
    return out


def _mean_sd(values: list[float], fmt: str = ".1f", seeds: int = 1) -> str:
    """``mean`` for one seed, ``mean ± sd`` for several (sd over seeds, ddof 1); `` (n=k)`` where a
    point has fewer than the table's ``seeds``."""
    n = f" (n={len(values)})" if len(values) < seeds else ""
    if len(values) == 1:
        return format(values[0], fmt) + n
    return f"{format(float(np.mean(values)), fmt)} ± {format(float(np.std(values, ddof=1)), fmt)}{n}"


def smoothness_table(rows: list[dict], grids=(5, 15, 25)) -> str:
    """Markdown table of (mean, std) smoothness per model and grid size, 2-D latent runs only. With
    several seeds per model: each number is the mean over the seeds, and the seed-to-seed sd of the
    mean smoothness and of the reconstruction error follows it."""
    rows = [r for r in rows if r.get("latent_dim") == 2]
    seeds = max((len(v) for v in _by_point(rows, "reconstruction_mse_deg2").values()), default=1)
    head = ("| model | " + " | ".join(f"smoothness N={n} (mean, std; deg)" for n in grids) + f" | {MSE_HEADER} |"
            + (" seeds |" if seeds > 1 else ""))
    lines = [head, "|" + "---|" * (len(grids) + 2 + (seeds > 1))]
    means = {n: _by_point(rows, f"smoothness_mean_n{n}") for n in grids}
    stds = {n: _by_point(rows, f"smoothness_std_n{n}") for n in grids}
    mse = _by_point(rows, "reconstruction_mse_deg2")
    for point in sorted(mse):
        cells = []
        for n in grids:
            m, sd = means[n][point], stds[n][point]
            spread = f" ± {np.std(m, ddof=1):.1f}" if len(m) > 1 else ""
            cells.append(f"({np.mean(m):.1f}{spread}, {np.mean(sd):.1f})")
        lines.append(f"| {point[0]} | " + " | ".join(cells) + f" | {_mean_sd(mse[point])} |"
                     + (f" {len(mse[point])} |" if seeds > 1 else ""))
    return "\n".join(lines)


def reconstruction_table(rows: list[dict]) -> str:
    """Markdown table of reconstruction MSE (deg^2: the squared joint errors summed over the joints,
    averaged over grasps), one row per latent dim, one column per model, mean ± sd over seeds where a
    point has several; the lowest mean of each row in bold (the numbers behind Figure 3.5)."""
    models = sorted({r["model"] for r in rows})
    cell = _by_point(rows, "reconstruction_mse_deg2")
    seeds = max(len(v) for v in cell.values())
    lines = [f"{MSE_HEADER}:", "", "| latent dim | " + " | ".join(models) + " |", "|" + "---|" * (len(models) + 1)]
    for d in sorted({r["latent_dim"] for r in rows}):
        values = {m: cell[(m, d)] for m in models if (m, d) in cell}
        best = min(np.mean(v) for v in values.values())
        fmt = lambda m: "-" if m not in values else (f"**{_mean_sd(values[m], seeds=seeds)}**"
                                                       if np.mean(values[m]) == best else _mean_sd(values[m], seeds=seeds))
        lines.append(f"| {d} | " + " | ".join(fmt(m) for m in models) + " |")
    return "\n".join(lines)


def reconstruction_plot(rows: list[dict], path: Path) -> Path:
    """Reconstruction error against latent dimension, one line per model (Figure 3.5), the mean over
    seeds with error bars of +-1 sd over seeds where a point has several; with a single latent
    dimension, one bar per model. Distinct markers and line styles keep overlapping models visible;
    the legend sits outside the axes."""
    cell = _by_point(rows, "reconstruction_mse_deg2")
    models = sorted({m for m, _ in cell})
    dims = sorted({d for _, d in cell})
    seeds = max(len(v) for v in cell.values())
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    if len(dims) == 1:
        values = [float(np.mean(cell[m, dims[0]])) for m in models]
        errors = [float(np.std(cell[m, dims[0]], ddof=1)) if len(cell[m, dims[0]]) > 1 else 0.0 for m in models]
        bars = ax.barh(models, values, xerr=errors if seeds > 1 else None, color="tab:blue")
        ax.bar_label(bars, fmt="%.1f", padding=3, fontsize=8)
        ax.set(xlabel="reconstruction MSE (deg$^2$)", ylabel="model", xlim=(0, max(values) * 1.2))
        ax.invert_yaxis()
        title = f"Reconstruction error, {dims[0]}-D latent space"
    else:
        for k, name in enumerate(models):
            pts = sorted(d for m, d in cell if m == name)
            mean = [float(np.mean(cell[name, d])) for d in pts]
            sd = [float(np.std(cell[name, d], ddof=1)) if len(cell[name, d]) > 1 else 0.0 for d in pts]
            ax.errorbar(pts, mean, yerr=sd if seeds > 1 else None, marker="osD^vP*X"[k % 8], ms=4, capsize=2,
                        linestyle=("-", "--", ":", "-.")[k % 4], label=name)
        ax.set(xlabel="latent dimensions", ylabel="reconstruction MSE (deg$^2$)", yscale="log", xticks=dims)
        resolved = [float(np.mean(v)) for v in cell.values() if np.mean(v) > 1e-3]  # below: numerically zero
        if resolved:
            ax.set_ylim(bottom=0.3 * min(resolved))  # an exact fit (PCA at full rank) runs off the bottom
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
        title = "Reconstruction error against latent dimensions (thesis Figure 3.5)"
    used = ", ".join(str(v) for v in sorted({r["seed"] for r in rows if r.get("seed") is not None}))
    bars_note = (f"\nmean of {seeds} seeds, error bars +-1 sd over seeds" if seeds > 1
                 else f"\none run per point (seed {used})" if used else "")
    ax.set_title(f"{title}\n(squared joint errors summed over the joints, averaged over grasps){bars_note}", fontsize=9)
    return save_figure(fig, path, dpi=120)


def write_report(sweep_dir: Path, smoothness_grids=(5, 15, 25)) -> dict[str, Path]:
    """The chapter-3 report of a synergy sweep: smoothness and reconstruction tables (markdown) and
    the Figure 3.5 plot, one set per joint set the runs were evaluated on (the default set under the
    plain names, another set with its name appended, e.g. ``smoothness_table_all.md``)."""
    sweep_dir = Path(sweep_dir)
    outputs = {}
    rows, skipped = collect_metrics(sweep_dir)
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no finished run with a metrics.json (run launchers/synergy.py "
                                f"--multirun first){'. ' + skipped if skipped else ''}")
    for joints, rows in by_joint_set(rows).items():
        suffix, label = ("", "") if joints == DEFAULT_JOINTS else (f"_{joints}", f" ({joints} joints)")
        note = f"Metrics over the {joints} joints ({rows[0].get('n_metric_joints', '?')} posture entries).\n\n"
        note += f"{skipped}\n\n" if skipped else ""
        smooth, rec = sweep_dir / f"smoothness_table{suffix}.md", sweep_dir / f"reconstruction_table{suffix}.md"
        if any(r.get("latent_dim") == 2 for r in rows):
            outputs[f"smoothness table{label}"] = atomic_write_text(smooth, note + smoothness_table(rows, smoothness_grids) + "\n")
        outputs[f"reconstruction table{label}"] = atomic_write_text(rec, note + reconstruction_table(rows) + "\n")
        outputs[f"reconstruction plot{label}"] = reconstruction_plot(rows, sweep_dir / f"reconstruction_error{suffix}.png")
    return outputs


# Table 3.1 (thesis, Shadow hand, 438 teleoperated grasps): PCA's (mean, std) smoothness, degrees.
THESIS_PCA_SMOOTHNESS = {5: (14.0, 2.8), 15: (4.0, 0.8), 25: (2.3, 0.5)}


def idle_joints(hand, grasp_type: str) -> list[int]:
    """Indices of the joints of the digits that do not touch the object in ``grasp_type`` (no contact
    point of the type on any of the digit's bodies, ``digits`` / ``points`` in the hand config)."""
    import mujoco

    from tensorsyn.hands.mjcf import hand_model

    model = hand_model(hand)
    touching = {hand.contact_points[p].body for p in hand.grasp_type_specs[grasp_type].contacts}
    idle_bodies = {b for bodies in hand.digits.values() if not touching & set(bodies) for b in bodies}
    body_of = lambda j: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY,
                                          model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)])
    return [i for i, j in enumerate(hand.joints) if body_of(j) in idle_bodies]


def dataset_spread(td, hand, grasp_types: list[str], grids=(5, 15, 25)) -> tuple[dict, str]:
    """How much the grasps spread, next to Table 3.1's PCA row: per grasp type the per-joint standard
    deviation (degrees; mean and max over the joints that move), of the idle fingers' joints
    (:func:`idle_joints`: median and max) and within an object x side cell (an operator's repeats),
    the share of the posture variance between the types' mean postures, and a 2-D PCA's smoothness
    on the whole set over the independent joints, like Table 3.1 (for PCA a direct function of the
    spread along its first two components)."""
    import torch

    from tensorsyn.data import schema
    from tensorsyn.synergy.metrics import metric_joints, smoothness
    from tensorsyn.synergy.pca import PCA

    q = torch.rad2deg(td[schema.POSTURE].double())
    moving = q.std(0, correction=0) > 1e-6 if len(q) > 1 else torch.zeros(q.shape[1], dtype=torch.bool)
    if int(moving.sum()) < 2:
        return {"grasps": len(q)}, f"Spread of {len(q)} grasps: too few distinct postures to report."
    types = schema.decode(td[schema.GRASP_TYPE], grasp_types)
    cell = td[schema.OBJECT_ID] * 100 + td[schema.SIDE_ID]
    rows, between = [], torch.zeros(q.shape[1], dtype=torch.float64)
    for t in sorted(set(types)):
        mask = torch.tensor([x == t for x in types])
        std = q[mask].std(0, correction=0)
        idle = [i for i in idle_joints(hand, t) if moving[i]]
        within = [q[mask & (cell == c)].std(0, correction=0)[moving].mean() for c in cell[mask].unique()
                  if int((mask & (cell == c)).sum()) > 1]
        between += mask.sum() * (q[mask].mean(0) - q.mean(0)) ** 2
        rows.append({"grasp_type": t, "grasps": int(mask.sum()), "joint_std_mean": float(std[moving].mean()),
                     "joint_std_max": float(std[moving].max()),
                     "idle_joint_std_median": float(std[idle].median()) if idle else float("nan"),
                     "idle_joint_std_max": float(std[idle].max()) if idle else float("nan"),
                     "within_cell_std_mean": float(torch.stack(within).mean()) if within else float("nan")})
    total = q.var(0, correction=0).sum() * len(q)
    pca = PCA(hand, latent_dim=2).fit(td, seed=0)
    smooth = {n: smoothness(pca, td, n, metric_joints(hand)) for n in grids}  # the default joint set, as Table 3.1
    overall = q.std(0, correction=0)[moving]
    out = {"grasps": len(q), "joint_std_median": float(overall.median()), "joint_std_max": float(overall.max()),
           "between_type_variance_share": float(between.sum() / total), "per_type": rows,
           "pca_smoothness": {n: [s.mean, s.std] for n, s in smooth.items()}}
    lines = [f"Spread of {len(q)} grasps (commanded postures, degrees; joints that move): per-joint std median "
             f"{out['joint_std_median']:.1f}, max {out['joint_std_max']:.1f}; "
             f"{100 * out['between_type_variance_share']:.0f}% of the posture variance is between the types' mean postures.",
             "", "| grasp type | grasps | joint std mean / max | idle-finger joint std median / max | within object x side cell (mean joint std) |",
             "|---|---:|---|---|---|"]
    lines += [f"| {r['grasp_type']} | {r['grasps']} | {r['joint_std_mean']:.1f} / {r['joint_std_max']:.1f} | "
              f"{r['idle_joint_std_median']:.1f} / {r['idle_joint_std_max']:.1f} | {r['within_cell_std_mean']:.1f} |" for r in rows]
    lines += ["", f"| 2-D PCA smoothness (mean, std; deg; {len(metric_joints(hand))} independent joints) | " + " | ".join(f"N={n}" for n in grids) + " |",
              "|---|" + "---|" * len(grids),
              "| this dataset | " + " | ".join(f"({smooth[n].mean:.1f}, {smooth[n].std:.1f})" for n in grids) + " |",
              "| thesis Table 3.1 (438 teleoperated Shadow grasps) | "
              + " | ".join(str(THESIS_PCA_SMOOTHNESS.get(n, "-")) for n in grids) + " |"]
    return out, "\n".join(lines)


def write_dataset_spread(td, hand, run_dir: Path) -> str:
    """:func:`dataset_spread` of the verified grasps, written to ``dataset_spread.md`` / ``.json`` in ``run_dir``."""
    from tensorsyn.data import schema
    from tensorsyn.runs import atomic_write_text

    stats, text = dataset_spread(td[td[schema.VERIFIED]] if schema.VERIFIED in td.keys() else td, hand,
                                 hand.grasp_type_names)
    atomic_write_text(Path(run_dir) / "dataset_spread.json", json.dumps(stats, indent=2))
    atomic_write_text(Path(run_dir) / "dataset_spread.md", text + "\n")
    return text


# ---- the chapter-3 results page (launchers/report.py report=thesis) ------------------------------
_SWEEP = "outputs/thesis/chapter3/synergy"
_MODELS = "pca,ae,vae,cvae,bcgplvm_linear,bcgplvm_mlp,bcgplvm_rbf"
_SUBDIR = "'hydra.sweep.subdir=${evaluation.joints}/${hydra:runtime.choices.model}_d${model.latent_dim}_s${seed}'"
_COMMON = f"seed=0,1,2 model={_MODELS} figures=false progress=false hydra.sweep.dir={_SWEEP} {_SUBDIR}"
SYNERGY_COMMANDS = [
    f"python launchers/synergy.py --multirun model.latent_dim=2 {_COMMON}   # Table 3.1",
    f"python launchers/synergy.py --multirun model.latent_dim=2 evaluation.joints=all {_COMMON}   # the all-entries variant",
    f"python launchers/synergy.py --multirun 'model.latent_dim=1,4,8,16,24' {_COMMON}   # Figure 3.5 (with dim 2 above)",
]


def _seed_values(rows: list[dict], model: str, dim: int, key: str) -> dict[int, float]:
    return {int(r.get("seed", 0)): float(r[key]) for r in rows if r["model"] == model and r["latent_dim"] == dim and key in r}


def _paired(better: dict[int, float], worse: dict[int, float]) -> tuple[list[float], list[float]]:
    seeds = sorted(set(better) & set(worse))
    return [better[s] for s in seeds], [worse[s] for s in seeds]


def _lower_is_better(claim: str, rows: list[dict], dim: int, key: str, winner: str, others: list[str]):
    """Verdicts of "``winner`` has the lowest ``key``" against each of ``others``, paired by training
    seed (judge_seeds on other - winner, so *holds* = the winner's value is lower)."""
    from tensorsyn.stats import judge_seeds, not_answerable

    out = []
    mine = _seed_values(rows, winner, dim, key)
    for other in others:
        theirs = _seed_values(rows, other, dim, key)
        if not mine or not theirs:
            out.append(not_answerable(f"{claim} vs {other}", f"no {winner} or {other} run at latent dim {dim}"))
            continue
        worse, better = _paired(theirs, mine)  # value(other) - value(winner) > 0 holds
        out.append(judge_seeds(f"{claim} vs {other}", [-b for b in better], [-w for w in worse]))
    return out


def _runner_up(rows: list[dict], dim: int, key: str, winner: str) -> str | None:
    """The other model with the lowest seed-mean ``key`` at ``dim``: beating it is being lowest."""
    means = {m: np.mean(list(_seed_values(rows, m, dim, key).values())) for m in sorted({r["model"] for r in rows})
             if m != winner and _seed_values(rows, m, dim, key)}
    return min(means, key=means.get) if means else None


def table31_verdicts(rows: list[dict], grids=(5, 15, 25), table: str = "Table 3.1") -> list:
    """The thesis' Table 3.1 / Figure 3.5 claims (3.2.2), each judged over training seeds (``table``:
    the smoothness table's name in the claims, "Table 3.2" for the iCub's)."""
    from tensorsyn.stats import judge, not_answerable, t_interval

    verdicts = []
    for n in grids:
        key = f"smoothness_mean_n{n}"
        others = [m for m in ("pca", "ae", "vae") if _seed_values(rows, m, 2, key)]
        best = _runner_up(rows, 2, key, "cvae")
        verdicts += _lower_is_better(f"{table}: cVAE smoother (lower mean smoothness, N={n}, deg)", rows, 2, key,
                                     "cvae", others + ([best] if best and best not in others else []))
    for n in grids:
        key, best = f"smoothness_std_n{n}", _runner_up(rows, 2, f"smoothness_std_n{n}", "pca")
        if best:
            verdicts += _lower_is_better(f"{table}: PCA lowest smoothness std (N={n}, deg; against the runner-up)",
                                         rows, 2, key, "pca", [best])
    for dim in sorted({r["latent_dim"] for r in rows}):
        best = _runner_up(rows, dim, "reconstruction_mse_deg2", "bcgplvm_rbf")
        if best and _seed_values(rows, "bcgplvm_rbf", dim, "reconstruction_mse_deg2"):
            verdicts += _lower_is_better(f"Figure 3.5: RBF BC-GPLVM lowest reconstruction error (dim {dim}, deg^2; "
                                         "against the runner-up)", rows, dim, "reconstruction_mse_deg2", "bcgplvm_rbf", [best])
    full = max((int(r.get("n_posture_entries", 0)) for r in rows), default=0)
    for model in ("vae", "cvae"):
        values = list(_seed_values(rows, model, full, "reconstruction_mse_deg2").values())
        claim = f"Figure 3.5: {model} error stays above 0 at the full latent dim (the KL term; dim {full}, deg^2)"
        if not values:
            verdicts.append(not_answerable(claim, f"no {model} run at the full latent dim ({full or 'unknown'})"))
            continue
        mean, low, high = t_interval(values)
        verdicts.append(judge(claim, mean, low, high, len(values), "training seeds"))
    return verdicts


def _joint_set_effect(default: list[dict], variant: list[dict], grids) -> str:
    """What counting every posture entry changes, at latent dim 2, seed means: each model's N=5
    smoothness and reconstruction MSE (default -> variant) and whether the N=5 ordering moves."""
    if not variant:
        return "not measured"
    key = f"smoothness_mean_n{grids[0]}"
    cells, order = [], {}
    for name, rows in (("default", default), ("variant", variant)):
        means = {m: np.mean(list(_seed_values(rows, m, 2, key).values())) for m in sorted({r["model"] for r in rows})
                 if _seed_values(rows, m, 2, key)}
        order[name] = sorted(means, key=means.get)
    for m in order["variant"]:
        s = [np.mean(list(_seed_values(rows, m, 2, k).values()) or [np.nan]) for rows in (default, variant)
             for k in (key, "reconstruction_mse_deg2")]
        cells.append(f"{m} {s[0]:.1f} -> {s[2]:.1f} deg, {s[1]:.0f} -> {s[3]:.0f} deg^2")
    same = "unchanged" if order["default"] == order["variant"] else f"{' < '.join(order['default'])} -> {' < '.join(order['variant'])}"
    return (f"latent dim 2, mean over seeds, N={grids[0]} smoothness and reconstruction MSE (independent -> all): "
            + "; ".join(cells) + f"; N={grids[0]} ordering {same}")


def thesis_parts(sweep_dir: Path, grids=(5, 15, 25)) -> list:
    """Table 3.1 and Figure 3.5 for the chapter-3 page: the tables over the default (independent)
    joints, the all-joints variant beside them, a verdict per claim over training seeds, and the
    departures with their effect measured from the variant runs."""
    from tensorsyn.results_page import Departure, PagePart

    sweep_dir, grids = Path(sweep_dir), tuple(grids)
    title = "Table 3.1 and Figure 3.5: smoothness and reconstruction error of the synergy models"
    rows, skipped = collect_metrics(sweep_dir) if sweep_dir.is_dir() else ([], "")
    if not rows:
        return [PagePart(title, commands=SYNERGY_COMMANDS,
                         notes=[f"No finished synergy run under `{sweep_dir}`: the commands above fill it.",
                                *([skipped] if skipped else [])])]
    sets = by_joint_set(rows)
    default, variant = sets.get(DEFAULT_JOINTS, []), sets.get("all", [])
    tables, notes = [], [skipped] if skipped else []
    for joints, rows in sets.items():
        n_joints = rows[0].get("n_metric_joints", "?")
        label = (f"over the {n_joints} independent joints" if joints == DEFAULT_JOINTS
                 else f"over {joints} {n_joints} posture entries (evaluation.joints={joints}, the variant)")
        if any(r["latent_dim"] == 2 for r in rows):
            tables.append((f"Table 3.1 (latent dim 2) {label}", smoothness_table(rows, grids)))
        tables.append((f"Figure 3.5: reconstruction error against latent dim {label}", reconstruction_table(rows)))
    seeds = sorted({int(r.get("seed", 0)) for r in default or variant})
    notes.append(f"Training seeds {seeds}; each cell is the mean over seeds ± their sd; verdicts are paired by seed "
                 "(t interval over seeds of the difference).")
    departures = [Departure("3.1.1", "reconstruction error and smoothness in the hand's joint space",
                            "the independent joints (`HandSpec.independent_joints`: not `fixed_joints`, not `coupled`; "
                            f"{default[0].get('n_metric_joints', '?') if default else '?'} on this hand)",
                            "evaluation.joints=all", _joint_set_effect(default, variant, grids))]
    verdicts = table31_verdicts(default, grids) if default else []
    if not default:
        notes.append(f"No run over the default ({DEFAULT_JOINTS}) joints: no verdicts.")
    return [PagePart(title, tables=tables, verdicts=verdicts, departures=departures, commands=SYNERGY_COMMANDS,
                     notes=notes)]
