"""Tables and plots of regrasp experiments: success per model (box plot over runs, thesis Figure
3.7), drift statistics, and whether smoothness or reconstruction error predicts success."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from tensorsyn.runs import atomic_write, atomic_write_text, finished_runs  # noqa: E402
from tensorsyn.stats import mcnemar_exact, wilson_interval  # noqa: E402

log = logging.getLogger(__name__)

RESULTS = "regrasp_results.npz"
MODEL_METRICS = "regrasp_models.json"


def save_results(run_dir: Path, results: dict[str, np.ndarray], model_metrics: dict[str, dict]) -> Path:
    """``regrasp_results.npz`` (one row per execution, seeds included) and ``regrasp_models.json``."""
    atomic_write_text(Path(run_dir) / MODEL_METRICS, json.dumps(model_metrics, indent=2))
    return atomic_write(Path(run_dir) / RESULTS, lambda f: np.savez_compressed(f, **results))


def load_results(run_dir: Path) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
    with np.load(Path(run_dir) / RESULTS) as f:
        results = {k: f[k] for k in f.files}
    path = Path(run_dir) / MODEL_METRICS
    return results, (json.loads(path.read_text()) if path.exists() else {})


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
    ax.set(ylabel="successful regrasps (%)", title="Regrasp success per model over the perturbed runs")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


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
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def claim_verdict(corr: list[dict], grid: int = 15) -> str:
    """Thesis 3.2.3: smoother latent spaces (lower smoothness) regrasp better; reconstruction error does not predict it."""
    by = {c["metric"]: c for c in corr}
    s, r = by.get(f"smoothness_mean_n{grid}"), by.get("reconstruction_mse_deg2")
    if s is None or r is None:
        return "not testable: needs at least 3 synergy models with metrics"
    holds = s["spearman"] < 0 and abs(s["spearman"]) > abs(r["spearman"])
    return (f"{'holds' if holds else 'does not hold'}: Spearman rho(smoothness N={grid}, success) = {s['spearman']:+.2f} "
            f"(p={s['spearman_p']:.2f}), rho(reconstruction MSE, success) = {r['spearman']:+.2f} (p={r['spearman_p']:.2f}), "
            f"over {s['n_models']} models (criterion: smoothness rho < 0 and larger in magnitude than reconstruction's)")


PAIR_CLASSES = ("same type", "cross type, both thumb-opposed", "with a grasp without thumb opposition")


def pair_class(results: dict[str, np.ndarray]) -> np.ndarray:
    """Per execution row, the index of its pair's class in ``PAIR_CLASSES``."""
    types, thumb, s, g = results["grasp_type"], results["thumb_opposed"], results["start"], results["goal"]
    return np.where(types[s] == types[g], 0, np.where(thumb[s] & thumb[g], 1, 2))


def pair_class_table(results: dict[str, np.ndarray], baseline: str = "joint") -> str:
    """Success by pair class, each with its 95% Wilson interval, and an exact McNemar test of each
    variant against ``baseline`` on the same executions (pair, run; starts that did not settle are
    excluded for every variant alike)."""
    names, cls = results["variants"].tolist(), pair_class(results)
    keep = ~results["excluded"]
    order = np.lexsort((results["run"], results["pair"]))  # every variant's rows in the same (pair, run) order
    head = ["variant", *PAIR_CLASSES, "all"] + ([f"vs {baseline}: only this / only {baseline}, p"] if baseline in names else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, name in enumerate(names):
        cells = []
        for mask in [cls == c for c in range(len(PAIR_CLASSES))] + [np.ones_like(keep)]:
            m = (results["variant"] == v) & keep & mask
            k, n = int(results["success"][m].sum()), int(m.sum())
            lo, hi = wilson_interval(k, n)
            cells.append(f"{100 * k / n:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] (n={n})" if n else "-")
        if baseline in names:
            mine, base = order[results["variant"][order] == v], order[results["variant"][order] == names.index(baseline)]
            ok = keep[mine]
            a, b, p = mcnemar_exact(results["success"][mine][ok], results["success"][base][ok])
            cells.append("-" if name == baseline else f"{a} / {b}, p={p:.3g}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(sweep_dir: Path, smoothness_grids=(5, 15, 25), correlation_grid: int = 15) -> dict[str, Path]:
    """Report of every regrasp run dir below ``sweep_dir``, written into that run dir."""
    sweep_dir = Path(sweep_dir)
    found, failed = finished_runs(sweep_dir, RESULTS)
    if failed:
        log.warning("skipping %d failed regrasp run(s) (run.json status is not ok): %s", len(failed),
                    ", ".join(str(p) for p in failed))
    if not found:
        raise FileNotFoundError(f"{sweep_dir}: no finished run with {RESULTS} (run launchers/regrasp.py first)")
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
                f"Thesis claim: {claim_verdict(corr, correlation_grid)}\n\n"
                f"## Grid smoothness next to the executed trajectories (success rate of each trajectory over "
                f"its runs against its largest waypoint step, start jump and goal error)\n\n"
                f"{trajectory_predictors(results, metrics, smoothness_grids)}\n")
        if "thumb_opposed" in results:
            text += f"\n## Success by pair class (95% Wilson intervals; exact McNemar test against joint)\n\n" \
                    f"{pair_class_table(results)}\n"
        outputs[prefix + "success table"] = atomic_write_text(run_dir / "regrasp_report.md", text)
        atomic_write_text(run_dir / "regrasp_summary.json", json.dumps({"rows": rows, "correlations": corr}, indent=2))
        outputs[prefix + "box plot"] = box_plot(success_by_run(results), run_dir / "regrasp_success_box.png")
        plot = correlation_plot(rows, run_dir / "regrasp_correlation.png", correlation_grid)
        if plot is not None:
            outputs[prefix + "correlation plot"] = plot
    return outputs
