"""Chapter-6 report from a multirun of ``launchers/tog.py``: Tables 6.1-6.4 and Figures 6.6-6.8.

Every run leaves ``metrics.json`` (the best checkpoint's, the last policy's and the random policy's
success = lift rate and oriented share among successes per intent and category, per unseen
variant), ``curve.csv`` (training episodes per iteration) and ``eval_outcomes.npz`` (per-episode
grasp-point distances to both targets). Rows are grouped by what the sweep varied.
"""

from __future__ import annotations

import csv
import json
import logging
import math
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tensorsyn.tools import CATEGORIES, INTENTS  # noqa: E402

THESIS = {"joint": 0.66, "pca": 0.71, "vae": 0.83}
log = logging.getLogger(__name__)


def collect(sweep_dir: Path) -> list[tuple[Path, dict]]:
    """The runs under ``sweep_dir`` with the thesis' measures (runs before them counted success differently)."""
    runs = [(p.parent, json.loads(p.read_text())) for p in sorted(Path(sweep_dir).rglob("metrics.json"))]
    old = [d for d, m in runs if "success_rate" in m and "measures" not in m]
    if old:
        log.warning("%d tog runs under %s predate success = lifted (first: %s); left out", len(old), sweep_dir, old[0])
    runs = [(d, m) for d, m in runs if "measures" in m]
    if not runs:
        raise FileNotFoundError(f"{sweep_dir}: no tog metrics.json (run launchers/tog.py --multirun first)")
    return runs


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


def tables(runs: list[tuple[Path, dict]]) -> str:
    """Markdown: Table 6.1 always, 6.2-6.4 where the sweep varied them, then one row per run."""
    ms = [m for _, m in runs]
    out = []
    by_space = defaultdict(list)
    for m in ms:
        if m["observe_category"] and (m["action_space"] == "joint" or m["latent_dim"] == 2):
            by_space[_setting(m), m["action_space"]].append(m)
    out.append(_table("Table 6.1: action spaces (latent dim 2, category observed)", "action space", by_space, THESIS))
    by_dim = defaultdict(list)
    for m in ms:
        if m["action_space"] == "vae" and m["observe_category"]:
            by_dim[_setting(m), m["latent_dim"]].append(m)
    if len({k for _, k in by_dim}) > 1:
        out.append(_table("Table 6.2: VAE latent dimensions", "latent dim", by_dim,
                          {1: 0.59, 2: 0.83, 3: 0.68, 4: 0.84, 5: 0.81}))
    by_cat = defaultdict(list)
    for m in ms:
        if m["action_space"] == "vae" and m["latent_dim"] == 2:
            by_cat[_setting(m), "with category" if m["observe_category"] else "without category"].append(m)
    if len({k for _, k in by_cat}) > 1:
        out.append(_table("Table 6.3: object category observation", "policy", by_cat,
                          {"with category": 0.83, "without category": 0.82}))
    proposed = [m for m in ms if _is_proposed(m) and m.get("variants")]
    if proposed:
        out.append(_variant_table(proposed))
    lines = ["| run | robot | tools | envs | frames | iterations | training min | best at | success (best, 95% CI) | "
             "success (last) | oriented (best) | entropy / dim (lowest, last) |", "|---" * 12 + "|"]
    for d, m in runs:
        lo, hi = m["trained"]["success_ci95"]
        capped = " (time-capped)" if m.get("time_capped") else ""
        lines.append(f"| {d.name} | {m['robot']} | {_tools(m)} | {m['n_envs']} | {m.get('frames')} | {m['iterations']}{capped} | "
                     f"{m.get('train_seconds', float('nan')) / 60:.1f} | {m.get('best_iteration')} | "
                     f"{100 * m['success_rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}] | "
                     f"{_mean_std([m.get('last', {}).get('success_rate', np.nan)])} | {_mean_std([m['oriented_share']])} | "
                     f"{_entropy(m)} |")
    out.append("### Runs\n\n" + "\n".join(lines))
    return "\n\n".join(out)


def plot_curves(curves: dict[str, list[dict]], path: Path, random: dict | None = None) -> Path:
    """Mean episode return, success rate and oriented share against frames, one line per run (Fig. 6.6 / 6.8)."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for name, rows in curves.items():
        if not rows:
            continue
        frames = np.array([r["frames"] for r in rows]) / 1000
        for ax, key in zip(axes, ("return", "success_rate", "oriented_share")):
            y = np.array([r[key] for r in rows], dtype=float)
            k = max(1, len(y) // 20)
            valid = np.isfinite(y)
            # trailing mean over k iterations, counting only the iterations that ended episodes
            total = np.convolve(np.where(valid, y, 0.0), np.ones(k))[:len(y)]
            count = np.convolve(valid.astype(float), np.ones(k))[:len(y)]
            smooth = total / np.maximum(count, 1)
            ax.plot(frames, smooth, label=name, lw=1.2)
    for ax, key, label in zip(axes, ("mean_return", "success_rate", "oriented_share"),
                              ("episode return", "success (lift) rate", "oriented share of successes")):
        if random and math.isfinite(random.get(key, math.nan)):
            ax.axhline(random[key], color="k", ls="--", lw=1, label="random policy")
        ax.set(xlabel="env steps (thousands)", ylabel=label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    runs = collect(sweep_dir)
    table = sweep_dir / "tog_tables.md"
    table.write_text(tables(runs) + "\n")
    randoms = [m["random"] for _, m in runs if "random" in m]
    random = {k: float(np.nanmean([r[k] for r in randoms])) for k in ("mean_return", "success_rate", "oriented_share")} if randoms else None
    figures = {"training curves": ("tog_curves.png", lambda m: True),
               "training curves, action spaces": ("tog_curves_action_spaces.png",
                                                  lambda m: m["observe_category"] and m["latent_dim"] in (None, 2)),
               "training curves, latent dims": ("tog_curves_latent_dims.png",
                                                lambda m: m["action_space"] == "vae" and m["observe_category"])}
    out = {"tables": table}
    for key, (name, keep) in figures.items():
        curves = {_label(m): read_curve(d / "curve.csv") for d, m in runs if keep(m) and (d / "curve.csv").is_file()}
        if curves and (key == "training curves" or len(curves) > 1):
            out[key] = plot_curves(curves, sweep_dir / name, random)
    for key, keep in (("distances to targets", _is_proposed),
                      ("distances to targets, no category",
                       lambda m: m["action_space"] == "vae" and m["latent_dim"] == 2 and not m["observe_category"])):
        by_setting = defaultdict(list)
        for d, m in runs:
            if keep(m):
                by_setting[_setting(m)].append(d)
        for setting, dirs in sorted(by_setting.items()):
            outcome = _merged_outcomes(dirs)
            if outcome is not None:
                slug = setting.replace(", ", "_").replace("+", "-").replace(" ", "_")
                name = f"tog_target_distances{'' if keep is _is_proposed else '_nocat'}_{slug}.png"
                out[f"{key} ({setting})"] = plot_target_distances(outcome, sweep_dir / name, f"{key}: {setting}, {len(dirs)} run(s)")
    return out
