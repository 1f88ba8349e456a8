"""Tables and plots of regrasp experiments: success per model (box plot over runs, thesis Figure
3.7), drift statistics, and whether smoothness or reconstruction error predicts success."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from tensorsyn.plotting import save_figure  # noqa: E402
from tensorsyn.regrasp.models import JOINT  # noqa: E402
from tensorsyn.runs import (  # noqa: E402
    RUN_RECORD, atomic_write, atomic_write_text, finished_runs, json_text, read_json, read_metrics, skipped_note,
)
from tensorsyn.stats import wilson_interval  # noqa: E402

log = logging.getLogger(__name__)

RESULTS = "regrasp_results.npz"
MODEL_METRICS = "regrasp_models.json"


def save_results(run_dir: Path, results: dict[str, np.ndarray], model_metrics: dict[str, dict]) -> Path:
    """``regrasp_results.npz`` (one row per execution, seeds included) and ``regrasp_models.json``."""
    atomic_write_text(Path(run_dir) / MODEL_METRICS, json_text(model_metrics))
    return atomic_write(Path(run_dir) / RESULTS, lambda f: np.savez_compressed(f, **results))


def load_results(run_dir: Path) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
    with np.load(Path(run_dir) / RESULTS) as f:
        results = {k: f[k] for k in f.files}
    path = Path(run_dir) / MODEL_METRICS
    return results, (read_metrics(path) if path.exists() else {})


def success_by_run(results: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """variant -> [runs] success % over that run's executions whose start grasp settled."""
    out = {}
    for v, name in enumerate(results["variants"].tolist()):
        rates = []
        for r in np.unique(results["run"]):
            m = (results["variant"] == v) & (results["run"] == r) & ~results["excluded"]
            rates.append(100.0 * results["success"][m].mean() if m.any() else np.nan)
        out[name] = np.asarray(rates)
    return out


def summary(results: dict[str, np.ndarray], model_metrics: dict[str, dict]) -> list[dict]:
    """One row per variant: success over runs, exclusions, drift of the objects still held."""
    rows = []
    for v, (name, rates) in enumerate(success_by_run(results).items()):
        m = results["variant"] == v
        ok = m & ~results["excluded"]
        held = ok & results["contacts_ok"]
        base = name.split("@")[0]
        rows.append({
            "variant": name, "success_mean": float(np.nanmean(rates)), "success_std": float(np.nanstd(rates)),
            "success_median": float(np.nanmedian(rates)), "success_runs": rates.tolist(),
            "executions": int(ok.sum()), "excluded": int((m & results["excluded"]).sum()),
            "contact_lost_pct": float(100 * (ok & ~results["contacts_ok"]).sum() / max(1, ok.sum())),
            "drift_median_cm": float(np.median(results["drift"][held]) * 100) if held.any() else np.nan,
            "drift_p90_cm": float(np.percentile(results["drift"][held], 90) * 100) if held.any() else np.nan,
            "rotation_median_deg": float(np.degrees(np.median(results["rotation"][held]))) if held.any() else np.nan,
            **({k: model_metrics[base][k] for k in model_metrics.get(base, {})}),
        })
    return rows


def success_table(rows: list[dict], grids=(5, 15, 25)) -> str:
    head = ("| variant | success % mean ± std over runs | median | executions | excluded | contact lost % "
            "| drift median / p90 (cm) | rotation median (deg) | " + " | ".join(f"smoothness N={n}" for n in grids)
            + " | reconstruction MSE (deg^2) |")
    lines = [head, "|" + "---|" * (9 + len(grids))]
    for r in rows:
        cells = [f"{r[f'smoothness_mean_n{n}']:.1f}" if f"smoothness_mean_n{n}" in r else "-" for n in grids]
        rec = f"{r['reconstruction_mse_deg2']:.0f}" if "reconstruction_mse_deg2" in r else "-"
        lines.append(f"| {r['variant']} | {r['success_mean']:.1f} ± {r['success_std']:.1f} | {r['success_median']:.1f} "
                     f"| {r['executions']} | {r['excluded']} | {r['contact_lost_pct']:.1f} "
                     f"| {r['drift_median_cm']:.2f} / {r['drift_p90_cm']:.2f} | {r['rotation_median_deg']:.1f} | "
                     + " | ".join(cells) + f" | {rec} |")
    return "\n".join(lines)


def correlations(rows: list[dict], grids=(5, 15, 25)) -> list[dict]:
    """Spearman and Pearson correlation of each metric with mean success, over the synergy models
    (unshifted; the joint baseline has no latent space). Lower smoothness = smoother."""
    models = [r for r in rows if "@" not in r["variant"] and "reconstruction_mse_deg2" in r]
    success = np.array([r["success_mean"] for r in models])
    out = []
    for key in [f"smoothness_mean_n{n}" for n in grids] + ["reconstruction_mse_deg2"]:
        if len(models) < 3 or not all(key in r for r in models):
            continue
        x = np.array([r[key] for r in models])
        rho, p_rho = stats.spearmanr(x, success)
        r_, p_r = stats.pearsonr(x, success)
        out.append({"metric": key, "n_models": len(models), "spearman": float(rho), "spearman_p": float(p_rho),
                    "pearson": float(r_), "pearson_p": float(p_r)})
    return out


def correlation_table(corr: list[dict]) -> str:
    lines = ["| metric vs success % | models | Spearman rho (p) | Pearson r (p) |", "|---|---|---|---|"]
    for c in corr:
        lines.append(f"| {c['metric']} | {c['n_models']} | {c['spearman']:+.2f} ({c['spearman_p']:.2f}) "
                     f"| {c['pearson']:+.2f} ({c['pearson_p']:.2f}) |")
    return "\n".join(lines)


def trajectory_features(results: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """[V, P] joint-space features of each trajectory (degrees, all joints): the jump from the held
    start posture to the first waypoint (= the start grasp's reconstruction error as executed), the
    largest step between waypoints (its abruptness: what latent smoothness is meant to bound) and the
    distance of the last waypoint from the goal grasp."""
    traj, grasp, pairs = results["trajectories"], results["grasp_posture"], results["pairs"]
    steps = np.linalg.norm(np.diff(traj, axis=2), axis=-1)
    return {"start jump": np.degrees(np.linalg.norm(traj[:, :, 0] - grasp[pairs[:, 0]], axis=-1)),
            "largest waypoint step": np.degrees(steps.max(-1)),
            "goal error": np.degrees(np.linalg.norm(traj[:, :, -1] - grasp[pairs[:, 1]], axis=-1))}


def trajectory_rates(results: dict[str, np.ndarray]) -> np.ndarray:
    """[V, P] success rate of each trajectory over its runs that were not excluded (NaN if none)."""
    V, P = len(results["variants"]), len(results["pairs"])
    ok = ~results["excluded"]
    n = np.zeros((V, P))
    hits = np.zeros((V, P))
    np.add.at(n, (results["variant"][ok], results["pair"][ok]), 1)
    np.add.at(hits, (results["variant"][ok], results["pair"][ok]), results["success"][ok])
    with np.errstate(invalid="ignore"):
        return hits / n


def trajectory_predictors(results: dict[str, np.ndarray], model_metrics: dict[str, dict] | None = None,
                          grids=(5, 15, 25)) -> str:
    """Spearman correlation of each trajectory feature with the trajectory's success rate, pooled
    over variants (with and without the joint baseline, whose start jump is 0) and within each, next
    to each model's grid smoothness (thesis 3.1.1: the mean decoded step between latent grid
    neighbours), the quantity the largest executed step is meant to follow."""
    if "trajectories" not in results:
        return "(results without trajectories: rerun the experiment for this table)"
    feats, rate = trajectory_features(results), trajectory_rates(results)
    names = results["variants"].tolist()
    model_metrics = model_metrics or {}
    groups = {"all variants": list(range(len(names))),
              "synergy models": [v for v, n in enumerate(names) if n != "joint"]}
    groups.update({n: [v] for v, n in enumerate(names)})
    lines = ["| trajectories of | grid smoothness N=" + "/".join(map(str, grids)) + " (deg) | n | "
             + " | ".join(f"{f} (deg): median, rho (p)" for f in feats) + " |",
             "|" + "---|" * (3 + len(feats))]
    for group, vs in groups.items():
        if not vs:
            continue
        y = rate[vs].ravel()
        keep = ~np.isnan(y)
        cells = []
        for f in feats.values():
            x = f[vs].ravel()[keep]
            rho, p = stats.spearmanr(x, y[keep]) if np.ptp(x) > 0 and np.ptp(y[keep]) > 0 else (np.nan, np.nan)
            cells.append(f"{np.median(x):.1f}, {rho:+.2f} ({p:.2g})")
        m = model_metrics.get(group.split("@")[0], {})
        grid = " / ".join(f"{m[f'smoothness_mean_n{n}']:.1f}" for n in grids) if all(
            f"smoothness_mean_n{n}" in m for n in grids) else "-"
        lines.append(f"| {group} | {grid} | {int(keep.sum())} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def box_plot(rates: dict[str, np.ndarray], path: Path) -> Path:
    """Success % of each variant over the runs (thesis Figure 3.7)."""
    fig, ax = plt.subplots(figsize=(max(4.0, 1.0 + 0.8 * len(rates)), 4))
    data = [r[~np.isnan(r)] for r in rates.values()]
    if any(len(d) for d in data):
        ax.boxplot(data)
        ax.set_xticks(range(1, len(rates) + 1), list(rates), rotation=30, ha="right", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no executions: every start grasp was excluded", ha="center", va="center",
                transform=ax.transAxes)
    runs = max((len(r) for r in rates.values()), default=0)
    ax.set(xlabel="model (variant)", ylabel="successful regrasps (%)",
           title=f"Regrasp success per model over {runs} perturbed run(s)")
    return save_figure(fig, path, dpi=120)


def correlation_plot(rows: list[dict], path: Path, grid: int = 15) -> Path | None:
    """Success against smoothness (N=``grid``) and against reconstruction error, one point per model."""
    models = [r for r in rows if "@" not in r["variant"] and f"smoothness_mean_n{grid}" in r]
    if not models:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for ax, key, label in ((axes[0], f"smoothness_mean_n{grid}", f"smoothness mean, N={grid} (deg; lower = smoother)"),
                           (axes[1], "reconstruction_mse_deg2", "reconstruction MSE (deg$^2$, sum over joints, mean over grasps)")):
        x, y = [r[key] for r in models], [r["success_mean"] for r in models]
        ax.scatter(x, y)
        for r, xi, yi in zip(models, x, y):
            ax.annotate(r["variant"], (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set(xlabel=label)
    axes[0].set(ylabel="successful regrasps (%)")
    fig.suptitle(f"Does smoothness (N={grid}) or reconstruction error predict regrasp success? One point per model",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)


def smoothness_success_verdict(points: list[tuple[str, float, float]], grid: int = 15, n_boot: int = 10_000,
                               seed: int = 0):
    """Thesis 3.2.3's claim, smoother latent spaces regrasp better, from (model, smoothness, success %)
    points (one per model and training seed): Spearman rho of smoothness (lower = smoother) with
    success over the points, with a percentile interval from resampling the *models* (each with all
    its seeds), so a model's seeds are never counted as independent models. The verdict is on -rho:
    *holds* when the interval of -rho is above 0 (the smoother, the more success)."""
    from tensorsyn.stats import judge, not_answerable

    claim = f"Figure 3.7: smoother latent space (N={grid}) -> higher regrasp success (-Spearman rho)"
    models = sorted({m for m, _, _ in points})
    if len(models) < 3:
        return not_answerable(claim, f"needs at least 3 synergy models with metrics, got {len(models)}")
    x = {m: [(s, y) for mm, s, y in points if mm == m] for m in models}

    def rho(sample):
        xy = np.array([p for m in sample for p in x[m]])
        return stats.spearmanr(xy[:, 0], xy[:, 1])[0] if np.ptp(xy[:, 0]) > 0 and np.ptp(xy[:, 1]) > 0 else np.nan
    estimate = rho(models)
    rng = np.random.default_rng(seed)
    boot = np.array([rho([models[i] for i in rng.integers(0, len(models), len(models))]) for _ in range(n_boot)])
    boot = boot[np.isfinite(boot)]
    if not np.isfinite(estimate) or boot.size < n_boot // 2:
        return not_answerable(claim, "smoothness or success does not vary over the models")
    low, high = np.percentile(-boot, [2.5, 97.5])
    seeds = len(points) // len(models)
    return judge(claim, -estimate, low, high, len(points), f"models x seeds ({len(models)} x {seeds}; bootstrap over models)",
                 reason=f"rho = {estimate:+.2f}")


PAIR_CLASSES = ("same type", "cross type, both thumb-opposed", "with a grasp without thumb opposition")


def pair_class(results: dict[str, np.ndarray]) -> np.ndarray:
    """Per execution row, the index of its pair's class in ``PAIR_CLASSES``."""
    types, thumb, s, g = results["grasp_type"], results["thumb_opposed"], results["start"], results["goal"]
    return np.where(types[s] == types[g], 0, np.where(thumb[s] & thumb[g], 1, 2))


def paired_by_pair(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float, int]:
    """a - b in percentage points over pairs, from [P, S] per-pair rates per training seed: each
    pair's rates are averaged over the seeds where both have one (its start settled), then
    :func:`tensorsyn.stats.paired_bootstrap` resamples the pairs. Returns (mean, low, high, pairs)."""
    from tensorsyn.stats import paired_bootstrap

    ok = ~(np.isnan(a) | np.isnan(b))
    keep = ok.any(-1)
    if not keep.any():
        return np.nan, np.nan, np.nan, 0
    with np.errstate(invalid="ignore"):
        mean_a, mean_b = (np.nanmean(np.where(ok, x, np.nan)[keep], -1) for x in (a, b))
    d, lo, hi = paired_bootstrap(100 * mean_a, 100 * mean_b)
    return d, lo, hi, int(keep.sum())


def paired_pairs(results: dict[str, np.ndarray], v: int, w: int) -> tuple[float, float, float, int]:
    """Variant ``v`` minus variant ``w`` in one run, the trajectory (pair) as the unit: its perturbed
    runs are averaged within it, never counted as independent (:func:`paired_by_pair`)."""
    rate = trajectory_rates(results)
    return paired_by_pair(rate[v][:, None], rate[w][:, None])


def pair_class_table(results: dict[str, np.ndarray], baseline: str = "joint") -> str:
    """Success by pair class, each with its 95% Wilson interval over executions (descriptive), and
    each variant against ``baseline`` on the same trajectories: the mean per-pair success difference
    with its bootstrap interval over pairs (:func:`paired_pairs`)."""
    names, cls = results["variants"].tolist(), pair_class(results)
    keep = ~results["excluded"]
    head = ["variant", *PAIR_CLASSES, "all"] + ([f"vs {baseline}: per-pair success difference (pp) [95% CI over pairs]"]
                                                if baseline in names else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, name in enumerate(names):
        cells = []
        for mask in [cls == c for c in range(len(PAIR_CLASSES))] + [np.ones_like(keep)]:
            m = (results["variant"] == v) & keep & mask
            k, n = int(results["success"][m].sum()), int(m.sum())
            lo, hi = wilson_interval(k, n)
            cells.append(f"{100 * k / n:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] (n={n})" if n else "-")
        if baseline in names:
            d, lo, hi, n = paired_pairs(results, v, names.index(baseline))
            cells.append("-" if name == baseline else f"{d:+.1f} [{lo:+.1f}, {hi:+.1f}] (n={n} pairs)")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _points(rows: list[dict], grid: int) -> list[tuple[str, float, float]]:
    """(model, smoothness N=grid, success %) of the unshifted synergy models of one run's summary."""
    key = f"smoothness_mean_n{grid}"
    return [(r["variant"], r[key], r["success_mean"]) for r in rows if "@" not in r["variant"] and key in r]


def write_report(sweep_dir: Path, smoothness_grids=(5, 15, 25), correlation_grid: int = 15) -> dict[str, Path]:
    """Report of every regrasp run dir below ``sweep_dir``, written into that run dir."""
    sweep_dir = Path(sweep_dir)
    found, skipped = finished_runs(sweep_dir, RESULTS)
    note = skipped_note(skipped, sweep_dir, log)
    if not found:
        raise FileNotFoundError(f"{sweep_dir}: no finished run with {RESULTS} (run launchers/regrasp.py first)"
                                f"{'. ' + note if note else ''}")
    outputs: dict[str, Path] = {}
    for run_dir in found:
        prefix = "" if run_dir == sweep_dir else f"{run_dir.relative_to(sweep_dir)}: "
        results, metrics = load_results(run_dir)
        rows = summary(results, metrics)
        corr = correlations(rows, smoothness_grids)
        settled = results["settle_held"]
        text = (f"## Regrasp success ({len(results['pairs'])} pairs x {len(np.unique(results['run']))} runs)\n\n"
                f"Start grasps that did not hold during the settle phase: {int((~settled).sum())} of {settled.size} "
                f"(start grasp x run); their executions are excluded.\n\n{success_table(rows, smoothness_grids)}\n\n"
                f"## Smoothness vs reconstruction error as predictors of success\n\n{correlation_table(corr)}\n\n"
                f"Thesis claim (one training seed: the interval is over models only):\n"
                f"{smoothness_success_verdict(_points(rows, correlation_grid), correlation_grid).markdown('.2f')}\n\n"
                f"## Grid smoothness next to the executed trajectories (success rate of each trajectory over "
                f"its runs against its largest waypoint step, start jump and goal error)\n\n"
                f"{trajectory_predictors(results, metrics, smoothness_grids)}\n")
        if "thumb_opposed" in results:
            text += f"\n## Success by pair class (95% Wilson intervals; paired bootstrap over pairs against joint)\n\n" \
                    f"{pair_class_table(results)}\n"
        outputs[prefix + "success table"] = atomic_write_text(run_dir / "regrasp_report.md", (f"{note}\n\n" if note else "") + text)
        atomic_write_text(run_dir / "regrasp_summary.json", json_text({"rows": rows, "correlations": corr}))
        outputs[prefix + "box plot"] = box_plot(success_by_run(results), run_dir / "regrasp_success_box.png")
        plot = correlation_plot(rows, run_dir / "regrasp_correlation.png", correlation_grid)
        if plot is not None:
            outputs[prefix + "correlation plot"] = plot
    return outputs


# ---- the chapter-3 results page (launchers/report.py report=thesis) ------------------------------
REGRASP_COMMAND = ("python launchers/regrasp.py --multirun seed=0,1,2 regrasp.anchor=none,start regrasp.pairs=32 "
                   "regrasp.models_from=outputs/thesis/chapter3/synergy/independent progress=false "
                   "hydra.sweep.dir=outputs/thesis/chapter3/regrasp   # 32 of the 240 ordered pairs (CPU budget); "
                   "leave out regrasp.pairs for all")
DEFAULT_ANCHOR, ANCHOR_VARIANT = "none", "start"


def load_runs(sweep_dir: Path) -> dict[str, dict[int, tuple[dict, dict]]]:
    """anchor -> training seed -> (results, model metrics) of every finished regrasp run below
    ``sweep_dir``; anchor and seed are read from each run's ``run.json`` (runs recorded before the
    anchor option existed used ``start``; a grasp set over every type is its own entry)."""
    found, skipped = finished_runs(sweep_dir, RESULTS)
    skipped_note(skipped, sweep_dir, log)
    runs: dict[str, dict[int, tuple[dict, dict]]] = {}
    for run_dir in found:
        record = read_json(run_dir / RUN_RECORD) if (run_dir / RUN_RECORD).exists() else {}
        config = record.get("config", {})
        anchor, seed = str(config.get("regrasp", {}).get("anchor", "start")), int(record.get("seed", 0) or 0)
        if config.get("grasp_set", {}).get("grasp_types", ()) is None:  # grasp_set=thesis_round_robin: every type
            anchor += ", every grasp type"
        if seed in runs.get(anchor, {}):
            log.warning("%s: a second regrasp run with anchor=%s, seed=%d; keeping the first", run_dir, anchor, seed)
            continue
        runs.setdefault(anchor, {})[seed] = load_results(run_dir)
    return runs


def _rates(seeds: dict[int, tuple[dict, dict]]) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(variants, [V, P, S] per-pair success rate per training seed, pairs) over runs that share
    their variants and pairs (the comparisons are paired by trajectory)."""
    first = next(iter(seeds.values()))[0]
    names, pairs = first["variants"].tolist(), first["pairs"]
    for results, _ in seeds.values():
        if results["variants"].tolist() != names or not np.array_equal(results["pairs"], pairs):
            raise ValueError("regrasp runs of one anchor differ in variants or pairs: they cannot be paired")
    return names, np.stack([trajectory_rates(r) for r, _ in seeds.values()], axis=-1), pairs


def success_cells(seeds: dict[int, tuple[dict, dict]]) -> dict[str, tuple[float, float, float, int]]:
    """variant -> mean over training seeds of its success % (each seed: mean over runs), 95% t interval."""
    from tensorsyn.stats import t_interval

    per: dict[str, list[float]] = {}
    for results, metrics in seeds.values():
        for row in summary(results, metrics):
            per.setdefault(row["variant"], []).append(row["success_mean"])
    return {v: (*t_interval(x), len(x)) for v, x in per.items()}


def _metric_means(seeds: dict[int, tuple[dict, dict]], key: str) -> dict[str, float]:
    per: dict[str, list[float]] = {}
    for _, metrics in seeds.values():
        for model, m in metrics.items():
            if key in m:
                per.setdefault(model, []).append(m[key])
    return {m: float(np.mean(v)) for m, v in per.items()}


def _correlation_points(seeds: dict[int, tuple[dict, dict]], grid: int) -> list[tuple[str, float, float]]:
    return [p for results, metrics in seeds.values() for p in _points(summary(results, metrics), grid)]


def thesis_parts(sweep_dir: Path, grids=(5, 15, 25), correlation_grid: int = 15) -> list:
    """Figure 3.7 for the chapter-3 page: success per model over training seeds for both anchors,
    each model against joint interpolation and the two anchors against each other with the
    trajectory (ordered pair) as the unit, the thesis' claims judged, the anchor departure with its
    measured effect. No runs: one part naming the command that makes them."""
    from tensorsyn.results_page import Departure, PagePart
    from tensorsyn.stats import judge, not_answerable

    sweep_dir, grids = Path(sweep_dir), tuple(grids)
    title = "Figure 3.7: in-hand regrasping in MuJoCo"
    runs = load_runs(sweep_dir) if sweep_dir.is_dir() else {}
    departure = Departure("3.1.4", "the trajectory is the decoded latent line, q_k = D(z_k), z_k evenly spaced from "
                          "E(q_start) to E(q_goal)", "`regrasp.anchor: none` (D(z_k))", f"regrasp.anchor={ANCHOR_VARIANT}")
    if DEFAULT_ANCHOR not in runs:
        return [PagePart(title, departures=[departure], commands=[REGRASP_COMMAND],
                         notes=[f"No finished regrasp run with the thesis' `anchor: {DEFAULT_ANCHOR}` under `{sweep_dir}`: "
                                "the command above fills it (anchors found: " + (", ".join(sorted(runs)) or "none") + ")."])]
    anchors = [a for a in (DEFAULT_ANCHOR, ANCHOR_VARIANT, *sorted(set(runs) - {DEFAULT_ANCHOR, ANCHOR_VARIANT})) if a in runs]
    cells = {a: success_cells(runs[a]) for a in anchors}
    smooth = _metric_means(runs[DEFAULT_ANCHOR], f"smoothness_mean_n{correlation_grid}")
    mse = _metric_means(runs[DEFAULT_ANCHOR], "reconstruction_mse_deg2")
    names, rates, pairs = _rates(runs[DEFAULT_ANCHOR])
    head = ["variant", *(f"success %, anchor={a}: mean over seeds [95% t CI], seeds" for a in anchors),
            f"smoothness N={correlation_grid} (deg)", "reconstruction MSE (deg^2)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v in sorted(names, key=lambda v: -cells[DEFAULT_ANCHOR][v][0]):
        row = []
        for a in anchors:
            m, lo, hi, n = cells[a].get(v, (np.nan, np.nan, np.nan, 0))
            row.append("-" if not n else f"{m:.1f} [{lo:.1f}, {hi:.1f}], {n}" if np.isfinite(lo) else f"{m:.1f}, {n}")
        row += [f"{smooth[v]:.1f}" if v in smooth else "-", f"{mse[v]:.0f}" if v in mse else "-"]
        lines.append("| " + " | ".join([v, *row]) + " |")
    tables = [("Success per model (thesis Figure 3.7)", "\n".join(lines))]

    # Trajectory-level paired comparisons: each variant against joint, per anchor; the anchors against each other.
    head = ["variant", *(f"vs joint, anchor={a}: per-pair success difference (pp) [95% CI over pairs]" for a in anchors)]
    if ANCHOR_VARIANT in runs:
        head.append(f"anchor {ANCHOR_VARIANT} - {DEFAULT_ANCHOR} (pp) [95% CI over pairs]")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    per_anchor = {a: _rates(runs[a]) for a in anchors}
    effects = []
    for v in names:
        if v == JOINT:
            continue
        row = []
        for a in anchors:
            n_a, r_a, _ = per_anchor[a]
            if v in n_a and JOINT in n_a:
                d, lo, hi, n = paired_by_pair(r_a[n_a.index(v)], r_a[n_a.index(JOINT)])
                row.append(f"{d:+.1f} [{lo:+.1f}, {hi:+.1f}] (n={n})")
            else:
                row.append("-")
        if ANCHOR_VARIANT in runs:
            n_s, r_s, p_s = per_anchor[ANCHOR_VARIANT]
            common = sorted(set(runs[DEFAULT_ANCHOR]) & set(runs[ANCHOR_VARIANT]))
            if v in n_s and np.array_equal(p_s, pairs) and common:
                si = [list(runs[ANCHOR_VARIANT]).index(s) for s in common]
                di = [list(runs[DEFAULT_ANCHOR]).index(s) for s in common]
                d, lo, hi, n = paired_by_pair(r_s[n_s.index(v)][:, si], rates[names.index(v)][:, di])
                row.append(f"{d:+.1f} [{lo:+.1f}, {hi:+.1f}] (n={n})")
                effects.append(f"{v} {d:+.1f} [{lo:+.1f}, {hi:+.1f}]")
            else:
                row.append("-")
        lines.append(f"| {v} | " + " | ".join(row) + " |")
    tables.append(("Paired comparisons, the trajectory (ordered grasp pair) as the unit: each pair's success rate "
                   "averaged over its perturbed runs and the training seeds, bootstrap over pairs", "\n".join(lines)))
    if effects:
        departure = Departure(departure.section, departure.thesis, departure.default, departure.variant,
                              f"success, {ANCHOR_VARIANT} - {DEFAULT_ANCHOR}, pp per pair [95% CI over {len(pairs)} pairs]: "
                              + "; ".join(effects))

    verdicts = []
    for a in anchors:
        v = smoothness_success_verdict(_correlation_points(runs[a], correlation_grid), correlation_grid)
        verdicts.append(type(v)(**{**v.__dict__, "claim": f"{v.claim}, anchor={a}"}))
    if "cvae" in names:
        for other in [n for n in names if n not in ("cvae",) and "@" not in n]:
            d, lo, hi, n = paired_by_pair(rates[names.index("cvae")], rates[names.index(other)])
            verdicts.append(judge(f"Figure 3.7: cVAE regrasps more often than {other} (anchor={DEFAULT_ANCHOR}, pp)",
                                  d, lo, hi, n, "trajectories (pairs; bootstrap)"))
    else:
        verdicts.append(not_answerable("Figure 3.7: cVAE regrasps more often than every other model", "no cvae variant ran"))
    seeds = {a: sorted(runs[a]) for a in anchors}
    first = next(iter(runs[DEFAULT_ANCHOR].values()))[0]
    runs_per = len(np.unique(first["run"]))
    notes = [f"Training seeds per anchor: {seeds}; {len(pairs)} ordered pairs x {runs_per} perturbed runs per trajectory "
             f"(the thesis: 240 x 5); {int(first['excluded'].sum())} of {first['excluded'].size} executions of seed "
             f"{sorted(runs[DEFAULT_ANCHOR])[0]} excluded (start grasp not settled).",
             "Figure 3.7's box plot over runs is replaced by the mean over training seeds with its 95% t interval; "
             "model comparisons are paired by trajectory (not by execution: the 5 perturbed runs of one trajectory "
             "are not independent)."]
    grasp_set = Departure("3.2.3", "16 grasps of the red box on its large side (types not given), all 240 ordered pairs",
                          "16 grasps of box_large side x, round robin over the thumb-opposed types there "
                          "(`grasp_set: default`; docs/usage/chapter3.md, \"The grasp set\")", "grasp_set=thesis_round_robin")
    return [PagePart(title, tables=tables, verdicts=verdicts, departures=[departure, grasp_set], commands=[REGRASP_COMMAND],
                     notes=notes)]
