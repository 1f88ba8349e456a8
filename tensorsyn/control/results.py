"""Tables and summary rates of the chapter-4 force experiments, from one row per episode."""

from __future__ import annotations

import math

COLUMNS = ("success", "dropped", "slip_mm", "peak_normal_n", "release_time_s", "post_release_speed", "drop_mass_kg")


def results_table(rows: list[dict]) -> str:
    """Markdown table, one line per experiment / prop / method."""
    head = "| experiment | prop | method | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(COLUMNS))]
    for r in rows:
        vals = [("nan" if isinstance(r[c], float) and math.isnan(r[c]) else f"{r[c]:.3g}") for c in COLUMNS]
        lines.append(f"| {r['experiment']} | {r['prop']} | {r['method']} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def success_and_drop_rates(rows: list[dict], methods: list[str]) -> dict[str, float]:
    """``<method>/success_rate`` and ``<method>/drop_rate`` over the episodes of each method."""
    out = {}
    for method in methods:
        picked = [r for r in rows if r["method"] == method]
        out[f"{method}/success_rate"] = sum(r["success"] for r in picked) / max(1, len(picked))
        out[f"{method}/drop_rate"] = sum(r["dropped"] for r in picked) / max(1, len(picked))
    return out
