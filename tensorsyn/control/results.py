"""Tables and summary rates of the chapter-4 force experiments, from one row per episode."""

from __future__ import annotations

import math

MASS_GROWTH = "mass_growth"   # the experiment whose rows the mass-growth table and plot count
COLUMNS = ("valid", "success", "dropped", "slip_mm", "peak_normal_n", "release_time_s", "post_release_speed",
           "false_release", "drop_mass_kg", "physics_error")


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    return "nan" if isinstance(value, float) and math.isnan(value) else f"{value:.3g}"


def results_table(rows: list[dict]) -> str:
    """Markdown table, one line per episode (experiment / prop / method / seed)."""
    head = "| experiment | prop | method | seed | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (4 + len(COLUMNS))]
    for r in rows:
        vals = [_fmt(r[c]) for c in COLUMNS]
        lines.append(f"| {r['experiment']} | {r['prop']} | {r['method']} | {r['seed']} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def summary(rows: list[dict], methods: list[str]) -> dict[str, float]:
    """Episode counts, invalid (set-up) and physics-error counts, and per method the success and
    drop rates over its valid episodes."""
    out = {"episodes": len(rows), "invalid": sum(not r["valid"] for r in rows),
           "physics_errors": sum(bool(r["physics_error"]) for r in rows)}
    for method in methods:
        picked = [r for r in rows if r["method"] == method and r["valid"]]
        out[f"{method}/valid_episodes"] = len(picked)
        out[f"{method}/success_rate"] = sum(r["success"] for r in picked) / max(1, len(picked))
        out[f"{method}/drop_rate"] = sum(r["dropped"] for r in picked) / max(1, len(picked))
    return out


def _stat(values: list[float]) -> str:
    """mean and range over seeds, NaNs dropped."""
    v = [x for x in values if isinstance(x, (int, float)) and not math.isnan(x)]
    if not v:
        return "-"
    mean = sum(v) / len(v)
    return f"{mean:.3g}" if len(v) == 1 else f"{mean:.3g} [{min(v):.3g}, {max(v):.3g}]"


def method_table(rows: list[dict]) -> str:
    """Markdown: per experiment / prop / method, valid episodes of all, then over the valid ones
    successes, drops, slip, peak normal force, release speed (mean [min, max] over seeds), false
    releases and physics errors (all episodes)."""
    head = ("| experiment | prop | method | valid | success | dropped | slip (mm) | peak normal (N) | "
            "release speed (m/s) | false releases | physics errors |")
    lines = [head, "|" + "---|" * 11]
    keys = list(dict.fromkeys((r["experiment"], r["prop"], r["method"]) for r in rows))
    for e, p, m in keys:
        group = [r for r in rows if (r["experiment"], r["prop"], r["method"]) == (e, p, m)]
        valid = [r for r in group if r["valid"]]
        lines.append(f"| {e} | {p} | {m} | {len(valid)}/{len(group)} | {sum(int(r['success']) for r in valid)}/{len(valid)} | "
                     f"{sum(int(r['dropped']) for r in valid)} | {_stat([r['slip_mm'] for r in valid])} | "
                     f"{_stat([r['peak_normal_n'] for r in valid])} | {_stat([r['post_release_speed'] for r in valid])} | "
                     f"{sum(int(r['false_release']) for r in valid)} | {sum(bool(r['physics_error']) for r in group)} |")
    return "\n".join(lines) + "\n"


def held_mass(row: dict) -> float:
    """kg the hand held: the mass at the drop, or the final mass if it never dropped."""
    return row["final_mass_kg"] if math.isnan(row["drop_mass_kg"]) else row["drop_mass_kg"]


def mass_table(rows: list[dict]) -> str:
    """Markdown, mass growth: per method the mass held (at the drop, or all of it), drops,
    peak normal force and slip, mean [min, max] over seeds."""
    coins = [r for r in rows if r["experiment"] == MASS_GROWTH]
    lines = ["| method | seeds | mass held (kg) | dropped | peak normal (N) | slip (mm) | physics errors |", "|" + "---|" * 7]
    for m in dict.fromkeys(r["method"] for r in coins):
        group = [r for r in coins if r["method"] == m]
        lines.append(f"| {m} | {len(group)} | {_stat([held_mass(r) for r in group])} | {sum(int(r['dropped']) for r in group)} | "
                     f"{_stat([r['peak_normal_n'] for r in group])} | {_stat([r['slip_mm'] for r in group])} | "
                     f"{sum(bool(r['physics_error']) for r in group)} |")
    return "\n".join(lines) + "\n"


def mass_plot(rows: list[dict], path) -> "Path | None":
    """Mass held per method (one dot per seed, bar = mean), the mass-growth experiment; None without its rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tensorsyn.control.plots import save_figure

    coins = [r for r in rows if r["experiment"] == MASS_GROWTH]
    if not coins:
        return None
    methods = list(dict.fromkeys(r["method"] for r in coins))
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, m in enumerate(methods):
        held = [1000 * held_mass(r) for r in coins if r["method"] == m]
        ax.bar(i, sum(held) / len(held), color="0.85", edgecolor="0.3")
        ax.scatter([i] * len(held), held, color="tab:red", zorder=3, s=18)
    ax.axhline(1000 * max(r["final_mass_kg"] for r in coins), color="k", ls=":", lw=1)
    ax.set_xticks(range(len(methods)), methods)
    ax.set_ylabel("mass held (g)")
    ax.set_title("Mass growth: mass held before the cup slipped\n(dots: seeds; dotted: all coins in)", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def write_report(rows: list[dict], out_dir) -> str:
    """``report.md`` (per-method tables, mass growth) and ``mass_growth.png`` in ``out_dir``; returns the text."""
    from pathlib import Path

    from tensorsyn.runs import atomic_write_text

    out_dir = Path(out_dir)
    text = "# Force experiments\n\n" + method_table(rows)
    if any(r["experiment"] == MASS_GROWTH for r in rows):
        text += "\n## Mass growth\n\n" + mass_table(rows)
        text += f"\n![mass growth]({mass_plot(rows, out_dir / 'mass_growth.png').name})\n"
    atomic_write_text(out_dir / "report.md", text)
    return text
