"""Chapter-6 report from a multirun of ``launchers/tog.py``: Tables 6.1-6.4 and Figures 6.6-6.8.

Every run leaves ``metrics.json`` (success and lift rates of the trained and the random policy,
per unseen variant), ``curve.csv`` (training episodes per iteration) and ``eval_outcomes.npz``
(per-episode grasp-point distances to both targets). Rows are grouped by what the sweep varied.
"""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tensorsyn.tools import CATEGORIES, INTENTS  # noqa: E402

THESIS = {"joint": 0.66, "pca": 0.71, "vae": 0.83}


def collect(sweep_dir: Path) -> list[tuple[Path, dict]]:
    runs = [(p.parent, json.loads(p.read_text())) for p in sorted(Path(sweep_dir).rglob("metrics.json"))]
    runs = [(d, m) for d, m in runs if "success_rate" in m]
    if not runs:
        raise FileNotFoundError(f"{sweep_dir}: no tog metrics.json (run launchers/tog.py --multirun first)")
    return runs


def read_curve(path: Path) -> list[dict]:
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def _mean_std(values) -> str:
    v = np.asarray(values, dtype=float)
    return f"{100 * v.mean():.0f}%" + (f" ± {100 * v.std():.0f}" if len(v) > 1 else "")


def _tools(m: dict) -> str:
    return "+".join(m["tools"])


def _setting(m: dict) -> str:
    """What a run trained on and for how long: rows of different robots, tool sets or frame budgets are never pooled."""
    return f"{m['robot']}, {_tools(m)}, {m['frames'] / 1000:.0f}k frames"


def _table(title: str, key_name: str, groups: dict, thesis: dict | None = None) -> str:
    """One row per (setting, key) of ``groups``: mean ± std over the runs in it."""
    header = f"| {key_name} | setting | runs | success (trained) | lift (trained) | success (random) | lift (random) |"
    lines = [f"### {title}", "", header + (" thesis |" if thesis else ""), "|---" * (7 + bool(thesis)) + "|"]
    for setting, key in sorted(groups, key=str):
        ms = groups[setting, key]
        cells = [str(key), setting, str(len(ms)), _mean_std([m["success_rate"] for m in ms]), _mean_std([m["lift_rate"] for m in ms]),
                 _mean_std([m.get("random", {}).get("success_rate", np.nan) for m in ms]),
                 _mean_std([m.get("random", {}).get("lift_rate", np.nan) for m in ms])]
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
            by_variant[name, _setting(m)].append(v["success_rate"])
    lines = ["### Table 6.4: unseen variants (VAE d2, category observed)", "",
             "| object | setting | runs | success |", "|---|---|---|---|"]
    by_category = defaultdict(dict)
    for (name, setting), v in by_variant.items():
        by_category[setting, name.partition("_")[0]][name] = v
    for (setting, category), rows in sorted(by_category.items()):
        lines += [f"| {name} | {setting} | {len(v)} | {_mean_std(v)} |" for name, v in sorted(rows.items())]
        lines.append(f"| **{category} average** | {setting} | | **{100 * np.mean([np.mean(v) for v in rows.values()]):.0f}%** |")
    return "\n".join(lines)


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
    lines = ["| run | robot | tools | envs | frames | training min | success | lift |", "|---|---|---|---|---|---|---|---|"]
    for d, m in runs:
        lines.append(f"| {d.name} | {m['robot']} | {_tools(m)} | {m['n_envs']} | {m.get('frames')} | "
                     f"{m.get('train_seconds', float('nan')) / 60:.1f} | {100 * m['success_rate']:.0f}% | {100 * m['lift_rate']:.0f}% |")
    out.append("### Runs\n\n" + "\n".join(lines))
    return "\n\n".join(out)


def plot_curves(curves: dict[str, list[dict]], path: Path, random: dict | None = None) -> Path:
    """Mean episode return and lift rate against frames, one line per run (Fig. 6.6 / 6.8)."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for name, rows in curves.items():
        if not rows:
            continue
        frames = np.array([r["frames"] for r in rows]) / 1000
        for ax, key in zip(axes, ("return", "lift_rate", "success_rate")):
            y = np.array([r[key] for r in rows], dtype=float)
            k = max(1, len(y) // 20)
            valid = np.isfinite(y)
            # trailing mean over k iterations, counting only the iterations that ended episodes
            total = np.convolve(np.where(valid, y, 0.0), np.ones(k))[:len(y)]
            count = np.convolve(valid.astype(float), np.ones(k))[:len(y)]
            smooth = total / np.maximum(count, 1)
            ax.plot(frames, smooth, label=name, lw=1.2)
    for ax, key, label in zip(axes, ("mean_return", "lift_rate", "success_rate"), ("episode return", "lift rate", "success rate")):
        if random:
            ax.axhline(random[key], color="k", ls="--", lw=1, label="random policy")
        ax.set(xlabel="env steps (thousands)", ylabel=label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_target_distances(outcome: dict, path: Path, title: str) -> Path:
    """Grasp point distance to the use vs the handoff target of lifted episodes: a row per object
    category in ``outcome``, a column per intent (Fig. 6.7)."""
    d, intent, lifted, category = outcome["target_distances"], outcome["intent"], outcome["lifted"] > 0, outcome["category"]
    present = sorted(set(category.tolist()))
    fig, axes = plt.subplots(len(present), 2, figsize=(8, 3.2 * len(present)), sharey=True, squeeze=False)
    for row, c in zip(axes, present):
        for i, (ax, name) in enumerate(zip(row, INTENTS)):
            keep = (intent == i) & lifted & (category == c)
            idx = np.arange(keep.sum())
            ax.scatter(idx, 100 * d[keep, 0], s=8, label="to use target")
            ax.scatter(idx, 100 * d[keep, 1], s=8, label="to handoff target")
            ax.set(title=f"{CATEGORIES[c]}, intent {name}: {int(keep.sum())} lifted", xlabel="lifted trial", ylabel="distance (cm)")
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
    random = {k: float(np.mean([r[k] for r in randoms])) for k in randoms[0]} if randoms else None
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
