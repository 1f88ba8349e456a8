"""Tables and summary rates of the chapter-4 force experiments, from one row per episode."""

from __future__ import annotations

import math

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
