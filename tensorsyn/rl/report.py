"""Chapter-6 report from tog runs: ``report=tog`` (tables and figures in a multirun dir) and the chapter-6
results page of ``report=thesis`` (:func:`thesis_parts`: intervals over seeds, verdicts, Figures 6.6-6.9).

Every run leaves ``metrics.json`` (the best checkpoint's, the last policy's and the random policy's
success = lift rate and oriented share among successes per intent and category, per unseen
variant), ``curve.csv`` (training episodes per iteration) and ``eval_outcomes.npz`` (per-episode
grasp-point distances to both targets). Rows are grouped by what the sweep varied.
"""

from __future__ import annotations

import csv
import logging
import math
import warnings
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tensorsyn.plotting import save_figure  # noqa: E402
from tensorsyn.benchmark import step_records  # noqa: E402
from tensorsyn.results_page import Departure, PagePart  # noqa: E402
from tensorsyn.runs import RUN_RECORD, finished_runs, read_json, read_metrics, skipped_note  # noqa: E402
from tensorsyn.stats import HOLDS, REVERSED, UNRESOLVED, Verdict, judge_seeds, t_interval  # noqa: E402
from tensorsyn.tools import CATEGORIES, INTENTS  # noqa: E402

THESIS = {"joint": 0.66, "pca": 0.71, "vae": 0.83}
log = logging.getLogger(__name__)


def collect(sweep_dir: Path) -> tuple[list[tuple[Path, dict]], str]:
    """The finished runs under ``sweep_dir`` with the thesis' measures (runs before them counted success
    differently), and the note naming the runs skipped (killed, failed) and why."""
    ok, skipped = finished_runs(sweep_dir, "metrics.json")
    note = skipped_note(skipped, sweep_dir, log)
    runs = [(d, read_metrics(d)) for d in ok]
    old = [d for d, m in runs if "success_rate" in m and "measures" not in m]
    if old:
        log.warning("%d tog runs under %s predate success = lifted (first: %s); left out", len(old), sweep_dir, old[0])
    runs = [(d, m) for d, m in runs if "measures" in m]
    if not runs:
        raise FileNotFoundError(f"{sweep_dir}: no tog metrics.json (run launchers/tog.py --multirun first)"
                                f"{'. ' + note if note else ''}")
    return runs, note


def read_curve(path: Path) -> list[dict]:
    with open(path) as f:
        return [{k: float(v) if v != "" else math.nan for k, v in row.items()} for row in csv.DictReader(f)]


def _mean_std(values) -> str:
    """Mean ± std over runs, in percent; runs with no value (no success to orient) are left out."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return "–"
    return f"{100 * v.mean():.0f}%" + (f" ± {100 * v.std():.0f}" if len(v) > 1 else "")


def _categories(ms: list[dict], key: str = "trained") -> str:
    """Per category: success, oriented share for use / handoff (means over runs)."""
    cats = sorted({c for m in ms for c in m[key]["by_category"]})
    if len(cats) < 2:
        return ""
    cells = []
    for c in cats:
        rows = [m[key]["by_category"][c] for m in ms if c in m[key]["by_category"]]
        cells.append(f"{c} {_mean_std([r['success_rate'] for r in rows])}, oriented "
                     f"{_mean_std([r['oriented_use'] for r in rows])} / {_mean_std([r['oriented_handoff'] for r in rows])}")
    return "; ".join(cells)


def _tools(m: dict) -> str:
    return "+".join(m["tools"])


def _setting(m: dict) -> str:
    """What a run trained on and for how long: rows of different robots, tool sets or frame budgets are never pooled."""
    return f"{m['robot']}, {_tools(m)}, {m['frames'] / 1000:.0f}k frames"


def _table(title: str, key_name: str, groups: dict, thesis: dict | None = None) -> str:
    """One row per (setting, key) of ``groups``: mean ± std over the runs in it, of the best checkpoint
    (the last policy's success next to it); oriented = share of the successes nearer the intent's target."""
    header = (f"| {key_name} | setting | runs | success (best) | success (last) | oriented, use | oriented, handoff "
              f"| success (random) | per category |")
    lines = [f"### {title}", "", header + (" thesis success |" if thesis else ""), "|---" * (9 + bool(thesis)) + "|"]
    for setting, key in sorted(groups, key=str):
        ms = groups[setting, key]
        t = [m["trained"] for m in ms]
        cells = [str(key), setting, str(len(ms)), _mean_std([x["success_rate"] for x in t]),
                 _mean_std([m.get("last", {}).get("success_rate", np.nan) for m in ms]),
                 _mean_std([x["oriented_use"] for x in t]), _mean_std([x["oriented_handoff"] for x in t]),
                 _mean_std([m.get("random", {}).get("success_rate", np.nan) for m in ms]), _categories(ms)]
        if thesis:
            cells.append(f"{100 * thesis[key]:.0f}%" if key in thesis else "")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _is_proposed(m: dict) -> bool:
    """The thesis' policy: VAE action space, latent dim 2, category observed."""
    return m["action_space"] == "vae" and m["latent_dim"] == 2 and m["observe_category"]


def _is_proposed_without_category(m: dict) -> bool:
    """Table 6.3's ablation of the proposed policy: the category not observed."""
    return m["action_space"] == "vae" and m["latent_dim"] == 2 and not m["observe_category"]


def _variant_table(ms: list[dict]) -> str:
    """Table 6.4: success per unseen variant and the mean per category, over the proposed policy's runs."""
    by_variant = defaultdict(list)
    for m in ms:
        for name, v in (m.get("variants") or {}).items():
            by_variant[name, _setting(m)].append(v)
    lines = ["### Table 6.4: unseen variants (VAE d2, category observed, best checkpoint)", "",
             "| object | setting | runs | success | oriented, use | oriented, handoff |", "|---|---|---|---|---|---|"]
    by_category = defaultdict(dict)
    for (name, setting), v in by_variant.items():
        by_category[setting, name.partition("_")[0]][name] = v
    for (setting, category), rows in sorted(by_category.items()):
        for name, v in sorted(rows.items()):
            lines.append(f"| {name} | {setting} | {len(v)} | {_mean_std([x['success_rate'] for x in v])} | "
                         f"{_mean_std([x['oriented_use'] for x in v])} | {_mean_std([x['oriented_handoff'] for x in v])} |")
        mean = np.mean([np.mean([x["success_rate"] for x in v]) for v in rows.values()])
        lines.append(f"| **{category} average** | {setting} | | **{100 * mean:.0f}%** | | |")
    return "\n".join(lines)


def _entropy(m: dict) -> str:
    """The training policy's lowest and last entropy per action dimension (a collapse shows here)."""
    lo, last = m.get("entropy_per_dim_min"), m.get("entropy_per_dim_last")
    return "–" if lo is None else f"{lo:.2f}, {last:.2f}"


THESIS_DIMS = {1: 0.59, 2: 0.83, 3: 0.68, 4: 0.84, 5: 0.81}                 # Table 6.2
THESIS_CATEGORY = {"with category": 0.83, "without category": 0.82}        # Table 6.3
THESIS_VARIANTS = {"hammer_1": 0.43, "hammer_2": 0.56, "hammer_3": 0.50, "flashlight_1": 0.59, "flashlight_2": 0.65,
                   "flashlight_3": 0.74, "bulb_1": 0.68, "bulb_2": 0.62, "bulb_3": 0.74}  # Table 6.4
THESIS_VARIANT_MEANS = {"hammer": 0.50, "flashlight": 0.66, "bulb": 0.68}


def _groups(ms: list[dict], keep, key) -> dict[tuple[str, object], list[dict]]:
    out = defaultdict(list)
    for m in ms:
        if keep(m):
            out[_setting(m), key(m)].append(m)
    return out


def table61_groups(ms: list[dict]) -> dict:
    """Table 6.1's runs by (setting, action space): category observed, the synergies at latent dim 2."""
    return _groups(ms, lambda m: m["observe_category"] and (m["action_space"] == "joint" or m["latent_dim"] == 2),
                   lambda m: m["action_space"])


def table62_groups(ms: list[dict]) -> dict:
    """Table 6.2's runs by (setting, latent dim): the VAE, category observed."""
    return _groups(ms, lambda m: m["action_space"] == "vae" and m["observe_category"], lambda m: m["latent_dim"])


def table63_groups(ms: list[dict]) -> dict:
    """Table 6.3's runs by (setting, with / without category): the VAE at latent dim 2."""
    return _groups(ms, lambda m: m["action_space"] == "vae" and m["latent_dim"] == 2,
                   lambda m: "with category" if m["observe_category"] else "without category")


def _runs_table(runs: list[tuple[Path, dict]], root: Path) -> str:
    """One row per run (its dir below ``root``): what it trained, its frames and times (training; the whole
    run's wall and CPU time), its result."""
    lines = ["| run | robot | tools | envs | frames | iterations | training min | wall min | CPU min | best at | "
             "success (best, 95% CI) | success (last) | oriented (best) | entropy / dim (lowest, last) |", "|---" * 14 + "|"]
    for d, m in runs:
        lo, hi = m["trained"]["success_ci95"]
        capped = " (time-capped)" if m.get("time_capped") else ""
        minutes = [f"{m[k] / 60:.1f}" if m.get(k) is not None else "-" for k in ("train_seconds", "wall_seconds", "cpu_seconds")]
        lines.append(f"| {d.relative_to(root)} | {m['robot']} | {_tools(m)} | {m['n_envs']} | {m.get('frames')} | "
                     f"{m['iterations']}{capped} | {' | '.join(minutes)} | {m.get('best_iteration')} | "
                     f"{100 * m['success_rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}] | "
                     f"{_mean_std([m.get('last', {}).get('success_rate', np.nan)])} | {_mean_std([m['oriented_share']])} | "
                     f"{_entropy(m)} |")
    return "\n".join(lines)


def tables(runs: list[tuple[Path, dict]], root: Path) -> str:
    """Markdown: Table 6.1 always, 6.2-6.4 where the sweep varied them, then one row per run (dirs below ``root``)."""
    ms = [m for _, m in runs]
    out = [_table("Table 6.1: action spaces (latent dim 2, category observed)", "action space", table61_groups(ms), THESIS)]
    by_dim = table62_groups(ms)
    if len({k for _, k in by_dim}) > 1:
        out.append(_table("Table 6.2: VAE latent dimensions", "latent dim", by_dim, THESIS_DIMS))
    by_cat = table63_groups(ms)
    if len({k for _, k in by_cat}) > 1:
        out.append(_table("Table 6.3: object category observation", "policy", by_cat, THESIS_CATEGORY))
    proposed = [m for m in ms if _is_proposed(m) and m.get("variants")]
    if proposed:
        out.append(_variant_table(proposed))
    out.append("### Runs\n\n" + _runs_table(runs, root))
    return "\n\n".join(out)


def plot_curves(curves: dict[str, list[dict]], path: Path, title: str, random: dict | None = None) -> Path:
    """Mean episode return, success rate and oriented share against frames, one line per run (Fig. 6.6 / 6.8).
    A window with no finished episode (or, for the oriented share, no success) is a gap, not a value."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), sharex=True)  # shared frames: a gap shows as one
    for name, rows in curves.items():
        if not rows:
            continue
        frames = np.array([r["frames"] for r in rows]) / 1000
        for ax, key in zip(axes, CURVE_KEYS):
            ax.plot(frames, _smooth(np.array([r[key] for r in rows], dtype=float)), label=name, lw=1.2)
    return _finish_curves(fig, axes, path, title, random)


def plot_seed_curves(groups: dict[str, list[list[dict]]], path: Path, title: str, random: dict | None = None) -> Path:
    """Per group (an action space, a latent dim), the mean over its seeds' runs (thick line) and one standard
    deviation either side (shaded), as the thesis' Figures 6.6 and 6.8; the curves are cut to the shortest run."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for name, runs in groups.items():
        runs = [r for r in runs if r]
        if not runs:
            continue
        n = min(len(r) for r in runs)
        frames = np.array([r["frames"] for r in runs[0][:n]]) / 1000
        for ax, key in zip(axes, CURVE_KEYS):
            y = np.array([_smooth(np.array([row[key] for row in r[:n]], dtype=float)) for r in runs])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a window where no seed has a value: a gap
                mean, std = np.nanmean(y, axis=0), np.nanstd(y, axis=0)
            line, = ax.plot(frames, mean, lw=1.8, label=f"{name} ({len(runs)} seed{'s' * (len(runs) > 1)})")
            if len(runs) > 1:
                ax.fill_between(frames, mean - std, mean + std, color=line.get_color(), alpha=0.2, lw=0)
    return _finish_curves(fig, axes, path, title, random)


CURVE_KEYS = ("return", "success_rate", "oriented_share")


def _smooth(y: np.ndarray) -> np.ndarray:
    """Trailing mean over a twentieth of the curve, counting only the iterations that ended episodes; a window
    with no finished episode (or, for the oriented share, no success) is NaN: matplotlib leaves a gap."""
    k = max(1, len(y) // 20)
    valid = np.isfinite(y)
    total = np.convolve(np.where(valid, y, 0.0), np.ones(k))[:len(y)]
    count = np.convolve(valid.astype(float), np.ones(k))[:len(y)]
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _finish_curves(fig, axes, path: Path, title: str, random: dict | None) -> Path:
    """The curve panels' labels, the random policy's level, the title; written to ``path``."""
    for ax, key, label in zip(axes, ("mean_return", "success_rate", "oriented_share"),
                              ("episode return", "success (lift) rate",
                               "oriented share of successes\n(gap: no success)")):
        if random and math.isfinite(random.get(key, math.nan)):
            ax.axhline(random[key], color="k", ls="--", lw=1, label="random policy")
        ax.set(xlabel="env steps (thousands)", ylabel=label)
    for ax in axes[1:]:
        ax.set_ylim(-0.02, 1.02)  # shares
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def plot_target_distances(outcome: dict, path: Path, title: str) -> Path:
    """Grasp point distance to the use vs the handoff target of successful (lifted) episodes: a row per
    object category in ``outcome``, a column per intent (Fig. 6.7)."""
    d, intent, lifted, category = outcome["target_distances"], outcome["intent"], outcome["success"] > 0, outcome["category"]
    present = sorted(set(category.tolist()))
    fig, axes = plt.subplots(len(present), 2, figsize=(8, 3.2 * len(present)), sharey=True, squeeze=False)
    for row, c in zip(axes, present):
        for i, (ax, name) in enumerate(zip(row, INTENTS)):
            keep = (intent == i) & lifted & (category == c)
            idx = np.arange(keep.sum())
            ax.scatter(idx, 100 * d[keep, 0], s=8, label="to use target")
            ax.scatter(idx, 100 * d[keep, 1], s=8, label="to handoff target")
            ax.set(title=f"{CATEGORIES[c]}, intent {name}: {int(keep.sum())} lifted", xlabel="lifted trial", ylabel="distance (cm)")
            if not keep.any():  # an empty panel says so rather than showing blank axes
                ax.text(0.5, 0.5, "no lifted trial", ha="center", va="center", transform=ax.transAxes, color="0.4")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def _label(m: dict) -> str:
    return (m["action_space"] + (f" d{m['latent_dim']}" if m["latent_dim"] else "")
            + ("" if m["observe_category"] else " no-cat") + ("" if m["tools"] == ["hammer"] else f" [{_tools(m)}]")
            + ("" if m["robot"] == "floating" else f" {m['robot']}") + f" s{m['seed']}")


def _merged_outcomes(dirs: list[Path]) -> dict[str, np.ndarray] | None:
    merged = defaultdict(list)
    for d in dirs:
        if (d / "eval_outcomes.npz").is_file():
            z = np.load(d / "eval_outcomes.npz")
            for k in z.files:
                merged[k].append(z[k])
    return {k: np.concatenate(v) for k, v in merged.items()} if merged else None


def write_report(sweep_dir: Path) -> dict[str, Path]:
    """tog_tables.md, training curves per action space (Fig. 6.6) and per latent dim (Fig. 6.8), and the
    grasp-point distances to the targets with (Fig. 6.7) and without (Fig. 6.9) the category observation."""
    sweep_dir = Path(sweep_dir)
    runs, skipped = collect(sweep_dir)
    table = sweep_dir / "tog_tables.md"
    table.write_text((f"{skipped}\n\n" if skipped else "") + tables(runs, sweep_dir) + "\n")
    random = _random_level(runs)
    figures = {"training curves": ("tog_curves.png", lambda m: True),
               "training curves, action spaces": ("tog_curves_action_spaces.png",
                                                  lambda m: m["observe_category"] and m["latent_dim"] in (None, 2)),
               "training curves, latent dims": ("tog_curves_latent_dims.png",
                                                lambda m: m["action_space"] == "vae" and m["observe_category"])}
    out = {"tables": table}
    for key, (name, keep) in figures.items():
        curves = {_label(m): read_curve(d / "curve.csv") for d, m in runs if keep(m) and (d / "curve.csv").is_file()}
        if curves and (key == "training curves" or len(curves) > 1):
            out[key] = plot_curves(curves, sweep_dir / name, f"TOG {key}: {len(curves)} run(s) of {sweep_dir.name}", random)
    for key, keep in (("distances to targets", _is_proposed), ("distances to targets, no category", _is_proposed_without_category)):
        by_setting = defaultdict(list)
        for d, m in runs:
            if keep(m):
                by_setting[_setting(m)].append(d)
        for setting, dirs in sorted(by_setting.items()):
            outcome = _merged_outcomes(dirs)
            if outcome is not None:
                name = f"tog_target_distances{'' if keep is _is_proposed else '_nocat'}_{_slug(setting)}.png"
                out[f"{key} ({setting})"] = plot_target_distances(outcome, sweep_dir / name, f"{key}: {setting}, {len(dirs)} run(s)")
    return out


# ---- the chapter-6 results page (launchers/report.py report=thesis, 'report.chapters=[chapter6]') ----------

PROTOCOL_SEEDS = {"Table 6.1": 5, "Table 6.2": 2, "Table 6.3": 2, "Table 6.4": 5}  # conf/benchmark/chapter6.yaml
PROTOCOL_FRAMES = {"Table 6.1": 2_000_000, "Table 6.2": 1_000_000, "Table 6.3": 1_000_000, "Table 6.4": 2_000_000}
BENCHMARK_COMMAND = "python launchers/benchmark.py benchmark=chapter6 out_dir={dir}"


def _by_seed(ms: list[dict]) -> dict[int, dict]:
    """One run per training seed (a repeated seed: the last one found)."""
    return {int(m["seed"]): m for m in ms}


def _pct_cell(values) -> str:
    """Mean over seeds in percent with its 95% t interval; one seed: its value and n=1; none: -."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if not len(v):
        return "-"
    mean, lo, hi = t_interval(100 * v)
    return f"{mean:.1f} [{lo:.1f}, {hi:.1f}]" if len(v) > 1 else f"{mean:.1f} (n=1)"


def _rate(m: dict, key: str, where: str = "trained") -> float:
    value = m[where].get(key) if where in m else None
    return math.nan if value is None else float(value)


def _per_tool(ms: list[dict]) -> str:
    """Success per evaluated tool over seeds, with the episodes each seed's evaluation gave that tool."""
    cats = [c for c in CATEGORIES if any(c in m["trained"]["by_category"] for m in ms)]
    cells = []
    for c in cats:
        rows = [m["trained"]["by_category"][c] for m in ms if c in m["trained"]["by_category"]]
        episodes = sorted(r.get("episodes") for r in rows if r.get("episodes") is not None)
        span = "" if not episodes else str(episodes[0]) if episodes[0] == episodes[-1] else f"{episodes[0]}-{episodes[-1]}"
        count = f" ({span} episodes)" if span else ""
        cells.append(f"{c} {_pct_cell([r['success_rate'] for r in rows])}{count}")
    return "; ".join(cells) or "-"


def _budget(setting_frames: int, table: str) -> str:
    need = PROTOCOL_FRAMES[table]
    return "" if setting_frames >= need else f" (below the protocol's {need / 1e6:.0f}M frames)"


def _compare(claim: str, better: dict[int, dict], worse: dict[int, dict], value, unit: str = "training seeds (paired), pp"):
    """Paired-by-seed verdict on ``value(better) - value(worse)`` (percent points) over their common seeds."""
    seeds = sorted(set(better) & set(worse))
    b = [100 * value(better[s]) for s in seeds]
    w = [100 * value(worse[s]) for s in seeds]
    keep = [i for i in range(len(seeds)) if math.isfinite(b[i]) and math.isfinite(w[i])]
    return judge_seeds(claim, [b[i] for i in keep], [w[i] for i in keep], unit,
                       reason=f"seeds {[seeds[i] for i in keep]}" if keep else
                       "no seed with a value on both sides (an oriented share needs a success)" if seeds else "no common seed")


def _settings(groups: dict) -> list[str]:
    """The settings (robot, tools, frames) of ``groups``, the largest budget first."""
    frames = {s: max(m["frames"] for (s2, _), ms in groups.items() if s2 == s for m in ms) for s, _ in groups}
    return sorted(frames, key=lambda s: (-frames[s], s))


def _missing(table: str, groups: dict, keys, sweep_dir: Path) -> list[str]:
    """Notes naming the rows with fewer seeds at the protocol's frame budget than its seed count, and the
    command that fills them."""
    need, frames = PROTOCOL_SEEDS[table], PROTOCOL_FRAMES[table]
    counts = {k: max((len(_by_seed([m for m in ms if m["frames"] >= frames])) for (_, k2), ms in groups.items() if k2 == k),
                     default=0) for k in keys}
    short = {k: n for k, n in counts.items() if n < need}
    if not short:
        return []
    return [f"{table}: fewer than the protocol's {need} seeds at >= {frames / 1e6:.0f}M frames for "
            + ", ".join(f"{k} ({n})" for k, n in short.items())
            + f"; `{BENCHMARK_COMMAND.format(dir=sweep_dir)}` runs what is missing (it skips the finished runs)."]


def _figure(path: Path) -> str:
    return f"![{path.stem}]({path.parent.name}/{path.name})"


def _random_level(runs: list[tuple[Path, dict]]) -> dict | None:
    randoms = [m["random"] for _, m in runs if "random" in m]
    if not randoms:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return {k: float(np.nanmean([np.nan if r.get(k) is None else r[k] for r in randoms]))
                for k in ("mean_return", "success_rate", "oriented_share")}


def _seed_curves(groups: dict, setting: str, label, figure_dir: Path, name: str, title: str, runs, random) -> Path | None:
    dirs = {id(m): d for d, m in runs}
    curves = {label(k): [read_curve(dirs[id(m)] / "curve.csv") for m in _by_seed(ms).values()
                         if (dirs[id(m)] / "curve.csv").is_file()]
              for (s, k), ms in sorted(groups.items(), key=lambda x: str(x[0][1])) if s == setting}
    curves = {k: v for k, v in curves.items() if v}
    if not curves:
        return None
    return plot_seed_curves(curves, figure_dir / name, f"{title}: {setting}", random)


def _distances(runs, keep, setting: str, figure_dir: Path, name: str, title: str) -> Path | None:
    dirs = [d for d, m in runs if keep(m) and _setting(m) == setting]
    outcome = _merged_outcomes(dirs)
    if outcome is None:
        return None
    return plot_target_distances(outcome, figure_dir / name, f"{title}: {setting}, best checkpoints of {len(dirs)} seed(s)")


def _slug(setting: str) -> str:
    return setting.replace(", ", "_").replace("+", "-").replace(" ", "_")


def _table61_part(runs, sweep_dir: Path, figure_dir: Path) -> PagePart:
    groups = table61_groups([m for _, m in runs])
    part = PagePart("Table 6.1 and Figures 6.6, 6.7: joint, PCA and VAE action spaces")
    random = _random_level(runs)
    spaces = [s for s in ("joint", "pca", "vae") if any(k == s for _, k in groups)]
    for setting in _settings(groups):
        head = ("| action space | seeds | success % (best checkpoint): mean [95% t CI] | oriented share %, use | "
                "oriented share %, handoff | success % per tool | success % (last policy) | success % (random) | thesis |")
        lines = [head, "|---" * 9 + "|"]
        by_space = {}
        for space in spaces:
            ms = list(_by_seed(groups.get((setting, space), [])).values())
            if not ms:
                continue
            by_space[space] = _by_seed(ms)
            lines.append(f"| {space} | {len(ms)} | {_pct_cell([_rate(m, 'success_rate') for m in ms])} | "
                         f"{_pct_cell([_rate(m, 'oriented_use') for m in ms])} | "
                         f"{_pct_cell([_rate(m, 'oriented_handoff') for m in ms])} | {_per_tool(ms)} | "
                         f"{_pct_cell([_rate(m, 'success_rate', 'last') for m in ms])} | "
                         f"{_pct_cell([_rate(m, 'success_rate', 'random') for m in ms])} | {100 * THESIS[space]:.0f}% |")
        frames = max(m["frames"] for ms in by_space.values() for m in ms.values())
        part.tables.append((f"Table 6.1, {setting}{_budget(frames, 'Table 6.1')}", "\n".join(lines)))
        verdicts = [_compare(f"Table 6.1 ({setting}): {a.upper() if a != 'joint' else a} lifts more often than "
                             f"{b.upper() if b != 'joint' else b} (thesis {100 * THESIS[a]:.0f}% vs {100 * THESIS[b]:.0f}%)",
                             by_space[a], by_space[b], lambda m: _rate(m, "success_rate"))
                    for a, b in (("vae", "pca"), ("pca", "joint"), ("vae", "joint")) if a in by_space and b in by_space]
        part.verdicts += verdicts
        curves = _seed_curves(groups, setting, str, figure_dir, f"fig6_6_action_spaces_{_slug(setting)}.png",
                              "Figure 6.6: training curves per action space, mean and std over seeds", runs, random)
        if curves is not None:
            part.tables.append((f"Figure 6.6, {setting}", _figure(curves)))
        dist = _distances(runs, _is_proposed, setting, figure_dir, f"fig6_7_target_distances_{_slug(setting)}.png",
                          "Figure 6.7: grasp point to the targets, VAE d2, category observed")
        if dist is not None:
            part.tables.append((f"Figure 6.7, {setting}: successful trials of the proposed policy", _figure(dist)))
    part.notes += _missing("Table 6.1", groups, ("joint", "pca", "vae"), sweep_dir)
    return part


def _table62_part(runs, sweep_dir: Path, figure_dir: Path) -> PagePart:
    groups = table62_groups([m for _, m in runs])
    part = PagePart("Table 6.2 and Figure 6.8: the VAE's latent dimension")
    dims = sorted({k for _, k in groups})
    random = _random_level(runs)
    for setting in _settings(groups):
        by_dim = {d: _by_seed(groups[setting, d]) for d in dims if (setting, d) in groups}
        if len(by_dim) < 2:
            continue
        lines = ["| latent dim | seeds | success % (best checkpoint): mean [95% t CI] | oriented share % | thesis |",
                 "|---|---|---|---|---|"]
        lines += [f"| {d} | {len(ms)} | {_pct_cell([_rate(m, 'success_rate') for m in ms.values()])} | "
                  f"{_pct_cell([_rate(m, 'oriented_share') for m in ms.values()])} | "
                  f"{f'{100 * THESIS_DIMS[d]:.0f}%' if d in THESIS_DIMS else '-'} |" for d, ms in by_dim.items()]
        frames = max(m["frames"] for ms in by_dim.values() for m in ms.values())
        part.tables.append((f"Table 6.2, {setting}{_budget(frames, 'Table 6.2')}", "\n".join(lines)))
        if 1 in by_dim:
            verdicts = [_compare(f"Table 6.2 ({setting}): latent dim {d} lifts more often than dim 1 "
                                 f"(thesis {f'{100 * THESIS_DIMS[d]:.0f}%' if d in THESIS_DIMS else '-'} vs 59%)",
                                 by_dim[d], by_dim[1], lambda m: _rate(m, "success_rate"))
                        for d in by_dim if d >= 2]
            part.verdicts += verdicts
        curves = _seed_curves({k: v for k, v in groups.items() if k[0] == setting}, setting, lambda d: f"d{d}", figure_dir,
                              f"fig6_8_latent_dims_{_slug(setting)}.png",
                              "Figure 6.8: training curves per latent dim, mean and std over seeds", runs, random)
        if curves is not None:
            part.tables.append((f"Figure 6.8, {setting}", _figure(curves)))
    if not part.tables:
        part.notes.append("No VAE runs at two or more latent dims in one setting.")
    part.notes += _missing("Table 6.2", groups, (1, 2, 3, 4, 5), sweep_dir)
    return part


def _similar(claim: str, v) -> "Verdict":
    """A claim of no difference: *reversed* when the interval excludes 0, else *unresolved* (an interval
    covering 0 agrees with the claim but does not show it)."""
    kind = REVERSED if v.verdict in (HOLDS, REVERSED) else UNRESOLVED
    return Verdict(claim, kind, v.estimate, v.low, v.high, v.n, v.unit, v.reason)


def _table63_part(runs, sweep_dir: Path, figure_dir: Path) -> PagePart:
    groups = table63_groups([m for _, m in runs])
    part = PagePart("Table 6.3 and Figure 6.9: the object category observed or not (VAE, latent dim 2)")
    for setting in _settings(groups):
        with_, without = (_by_seed(groups.get((setting, k), [])) for k in ("with category", "without category"))
        if not (with_ and without):
            continue
        lines = ["| policy | seeds | success % (best checkpoint): mean [95% t CI] | oriented share % | oriented, use | "
                 "oriented, handoff | thesis |", "|---" * 7 + "|"]
        for name, ms in (("with category", with_), ("without category", without)):
            lines.append(f"| {name} | {len(ms)} | " + " | ".join(_pct_cell([_rate(m, k) for m in ms.values()]) for k in
                         ("success_rate", "oriented_share", "oriented_use", "oriented_handoff"))
                         + f" | {100 * THESIS_CATEGORY[name]:.0f}% |")
        frames = max(m["frames"] for ms in (with_, without) for m in ms.values())
        part.tables.append((f"Table 6.3, {setting}{_budget(frames, 'Table 6.3')}", "\n".join(lines)))
        success = _compare("success", with_, without, lambda m: _rate(m, "success_rate"))
        verdicts = [_similar(f"Table 6.3 ({setting}): success is the same with and without the category "
                             "(thesis 83% vs 82%; with - without)", success)]
        verdicts += [_compare(f"Table 6.3 ({setting}): the oriented share{label} drops without the category "
                              "(with - without; thesis Figure 6.9)", with_, without, lambda m, k=key: _rate(m, k))
                     for key, label in (("oriented_share", ""), ("oriented_use", ", use"), ("oriented_handoff", ", handoff"))]
        part.verdicts += verdicts
        dist = _distances(runs, _is_proposed_without_category, setting, figure_dir, f"fig6_9_target_distances_nocat_{_slug(setting)}.png",
                          "Figure 6.9: grasp point to the targets, VAE d2, category not observed")
        if dist is not None:
            part.tables.append((f"Figure 6.9, {setting}: successful trials without the category", _figure(dist)))
    if not part.tables:
        part.notes.append("No pair of VAE (latent dim 2) runs with and without the category in one setting.")
    part.notes += _missing("Table 6.3", groups, ("with category", "without category"), sweep_dir)
    return part


def _table64_part(runs, sweep_dir: Path) -> PagePart:
    part = PagePart("Table 6.4: unseen variants of the three tools (the proposed policy's best checkpoints)")
    proposed = [m for _, m in runs if _is_proposed(m) and m.get("variants")]
    by_setting = defaultdict(list)
    for m in proposed:
        by_setting[_setting(m)].append(m)
    for setting, ms in sorted(by_setting.items()):
        seeds = _by_seed(ms)
        names = [n for n in THESIS_VARIANTS if any(n in m["variants"] for m in seeds.values())]
        names += sorted({n for m in seeds.values() for n in m["variants"]} - set(names))
        lines = ["| object | seeds | success % (episodes per seed) | oriented, use | oriented, handoff | thesis |",
                 "|---|---|---|---|---|---|"]
        per_category = defaultdict(list)
        for name in names:
            rows = [m["variants"][name] for m in seeds.values() if name in m["variants"]]
            per_category[name.partition("_")[0]].append(name)
            episodes = sorted({r.get("episodes") for r in rows if r.get("episodes") is not None})
            lines.append(f"| {name} | {len(rows)} | {_pct_cell([r['success_rate'] for r in rows])}"
                         f"{f' ({episodes[0]})' if len(episodes) == 1 else ''} | "
                         f"{_pct_cell([r['oriented_use'] for r in rows])} | {_pct_cell([r['oriented_handoff'] for r in rows])} | "
                         f"{f'{100 * THESIS_VARIANTS[name]:.0f}%' if name in THESIS_VARIANTS else '-'} |")
        means = {}
        for category, members in per_category.items():
            # per seed, the mean over the category's variants; then the interval over seeds
            means[category] = {s: float(np.mean([m["variants"][n]["success_rate"] for n in members]))
                               for s, m in seeds.items() if all(n in m["variants"] for n in members)}
            thesis = THESIS_VARIANT_MEANS.get(category)
            lines.append(f"| **{category} average** | {len(means[category])} | **{_pct_cell(means[category].values())}** | | | "
                         f"{'-' if thesis is None else f'**{100 * thesis:.0f}%**'} |")
        frames = max(m["frames"] for m in seeds.values())
        part.tables.append((f"Table 6.4, {setting}{_budget(frames, 'Table 6.4')}", "\n".join(lines)))
        verdicts = [_compare(f"Table 6.4 ({setting}): the {other} variants are lifted more often than the hammer's "
                             f"(thesis {100 * THESIS_VARIANT_MEANS[other]:.0f}% vs 50%)",
                             {s: {"v": v} for s, v in means[other].items()}, {s: {"v": v} for s, v in means["hammer"].items()},
                             lambda m: m["v"])
                    for other in ("flashlight", "bulb") if other in means and "hammer" in means]
        part.verdicts += verdicts
    if not by_setting:
        part.notes.append("No run of the proposed policy (VAE d2, category observed) evaluated the unseen variants "
                          "(`eval.variants=true`: the benchmark's `table61_vae` step).")
    part.notes += _missing("Table 6.4", {(s, "the proposed policy"): ms for s, ms in by_setting.items()},
                           ("the proposed policy",), sweep_dir)
    return part


def _run_record(d: Path) -> dict:
    """A run's ``run.json`` (its composed config and data manifest); empty for a run without one."""
    return read_json(d / RUN_RECORD) if (d / RUN_RECORD).is_file() else {}


def _departures(runs) -> list[Departure]:
    """The chapter's protocol table, the defaults read from the runs' recorded configs."""
    ms = [m for _, m in runs]
    records = [_run_record(d) for d, _ in runs]
    cfgs = [r["config"] for r in records if r.get("config")]
    cfg = cfgs[0] if cfgs else {}
    policy, task, train = cfg.get("policy", {}), cfg.get("task", {}).get("task", {}), cfg.get("train", {})
    hand = cfg.get("hand", {}).get("name", "shadow")
    rotation = {bool(c.get("task", {}).get("task", {}).get("rotation")) for c in cfgs}
    palm = ("6-DoF palm displacement per step (3 translations + a rotation vector)" if rotation == {True} else
            "3-D palm translation per step" if rotation == {False} else "mixed 3-D / 6-DoF palm runs" if rotation else
            "6-DoF palm displacement per step")
    gru = policy.get("recurrent", {}).get("hidden_size", "?")
    frames = sorted({m["frames"] for m in ms})
    episodes = sorted({m["trained"].get("episodes") for m in ms if m["trained"].get("episodes")})
    source = {(r.get("data_manifest") or {}).get("source") for r in records} - {None}
    return [
        Departure("6.2", "Seed Robotics hand (19 DoF) in IsaacGym (PhysX), 2048 parallel environments on a GPU",
                  f"{hand} hand in MuJoCo (`hand={hand}`), {train.get('n_envs', '?')} worlds per batch on CPU", "",
                  "not answerable here: no IsaacGym or Seed Robotics hand model"),
        Departure("6.1.2, 6.2", "7-DoF Kinova Gen3 arm; the policy outputs a 6-DoF end-effector pose for the OSC",
                  f"a floating palm (`robot=floating`): {palm}; every hand head leaves the wrist to the palm",
                  "robot=jaco env=composer", "not measured"),
        Departure("6.2", "GRU 768, then an ELU MLP 768-512-256", f"GRU {gru}, ELU MLP {policy.get('mlp', '?')}",
                  "scale=paper", "not measured"),
        Departure("6.2", "20,000 epochs x 2048 environments (horizon not given), 2 seeds",
                  f"frames per run: {', '.join(f'{f / 1e6:.2f}M' for f in frames) or '-'} "
                  f"({train.get('n_envs', '?')} envs x {train.get('steps_per_batch', '?')} steps x iterations); "
                  f"{PROTOCOL_SEEDS['Table 6.1']} seeds for Table 6.1, {PROTOCOL_SEEDS['Table 6.2']} for Tables 6.2, 6.3",
                  "scale=paper", "not measured"),
        Departure("6.3", "5000 evaluation trials per policy (Tables 6.1-6.3), 2000 per unseen object (Table 6.4)",
                  f"evaluation episodes per run: {', '.join(map(str, episodes)) or '-'}, tools drawn per episode "
                  "(about a third each); each unseen variant the same number", "", "-"),
        Departure("6.1.1", "ContactPose human grasps (2,596 after retargeting)",
                  "; ".join(sorted(source)) or "procedural demonstrations (synthetic)",
                  "grasps.contactpose_root=<dir>", "not answerable here: no ContactPose copy on this machine"),
    ]


def _runs_part(runs, sweep_dir: Path, note: str) -> PagePart:
    steps = step_records(sweep_dir)
    part = PagePart("Runs: frames, wall and CPU time", commands=[s["command"] for s in steps],
                    notes=[note] if note else [])
    part.tables.append((f"{len(runs)} finished run(s) below `{sweep_dir}`", _runs_table(runs, sweep_dir)))
    if steps:
        wall, cpu = sum(s["wall_seconds"] for s in steps), sum(s["cpu_seconds"] for s in steps)
        part.notes.append(f"{len(steps)} benchmark call(s): {wall / 3600:.2f} h wall, {cpu / 3600:.2f} h CPU in all "
                          "(each call's `benchmark_step.json`).")
    return part


def thesis_parts(sweep_dir: Path, figure_dir: Path) -> list:
    """The chapter-6 page parts from the tog runs below ``sweep_dir`` (any layout; a run's role is read from its
    metrics): Tables 6.1-6.4 with the mean over seeds and its 95% t interval, the paired-by-seed differences and
    verdicts of the thesis' claims, Figures 6.6-6.9 written into ``figure_dir`` (next to the page), the
    departures, every call of the benchmark with its times. No runs: one part naming the command."""
    sweep_dir, figure_dir = Path(sweep_dir), Path(figure_dir)
    commands = [BENCHMARK_COMMAND.format(dir=sweep_dir) + "   # Tables 6.1-6.4 (resumable)",
                f"python launchers/report.py report=thesis sweep_dir={sweep_dir.parent} 'report.chapters=[chapter6]'"]
    try:
        runs, note = collect(sweep_dir) if sweep_dir.is_dir() else ([], "")
    except FileNotFoundError as e:
        runs, note = [], str(e)
    if not runs:
        return [PagePart("Chapter 6 experiments", commands=commands, departures=_departures([]),
                         notes=[f"No finished tog run under `{sweep_dir}`: the first command fills it "
                                "(it skips what a previous call finished).", *([note] if note else [])])]
    figure_dir.mkdir(parents=True, exist_ok=True)
    parts = [_table61_part(runs, sweep_dir, figure_dir), _table62_part(runs, sweep_dir, figure_dir),
             _table63_part(runs, sweep_dir, figure_dir), _table64_part(runs, sweep_dir), _runs_part(runs, sweep_dir, note)]
    parts[0].commands, parts[0].departures = commands, _departures(runs)
    return parts
