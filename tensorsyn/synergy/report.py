"""Aggregate the metrics of a synergy sweep into the thesis' table and figure layouts."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def collect_metrics(sweep_dir: Path) -> list[dict]:
    """Every ``metrics.json`` below ``sweep_dir`` (one per run); a clear error if there is none."""
    rows = [json.loads(p.read_text()) for p in sorted(Path(sweep_dir).rglob("metrics.json"))]
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no metrics.json found (run launchers/synergy.py --multirun first)")
    return rows


def smoothness_table(rows: list[dict], grids=(5, 15, 25)) -> str:
    """Markdown table of (mean, std) smoothness per model and grid size, 2-D latent runs only."""
    head = "| model | " + " | ".join(f"N={n} (mu, sigma)" for n in grids) + " | reconstruction MSE (deg^2) |"
    lines = [head, "|" + "---|" * (len(grids) + 2)]
    for r in sorted((r for r in rows if r.get("latent_dim") == 2), key=lambda r: r["model"]):
        cells = [f"({r[f'smoothness_mean_n{n}']:.1f}, {r[f'smoothness_std_n{n}']:.1f})" for n in grids]
        lines.append(f"| {r['model']} | " + " | ".join(cells) + f" | {r['reconstruction_mse_deg2']:.1f} |")
    return "\n".join(lines)


def reconstruction_table(rows: list[dict]) -> str:
    """Markdown table of reconstruction MSE (deg^2), one row per latent dim, one column per model;
    the lowest error of each row in bold (the numbers behind Figure 3.5)."""
    models = sorted({r["model"] for r in rows})
    cell = {(r["model"], r["latent_dim"]): r["reconstruction_mse_deg2"] for r in rows}
    lines = ["| latent dim | " + " | ".join(models) + " |", "|" + "---|" * (len(models) + 1)]
    for d in sorted({r["latent_dim"] for r in rows}):
        values = {m: cell[(m, d)] for m in models if (m, d) in cell}
        best = min(values.values())
        fmt = lambda m: "-" if m not in values else (f"**{values[m]:.1f}**" if values[m] == best else f"{values[m]:.1f}")
        lines.append(f"| {d} | " + " | ".join(fmt(m) for m in models) + " |")
    return "\n".join(lines)


def reconstruction_plot(rows: list[dict], path: Path) -> Path:
    """Reconstruction error against latent dimension, one line per model (Figure 3.5)."""
    by_model = defaultdict(list)
    for r in rows:
        by_model[r["model"]].append((r["latent_dim"], r["reconstruction_mse_deg2"]))
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, pts in sorted(by_model.items()):
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=3, label=name)
    ax.set(xlabel="latent dimensions", ylabel="reconstruction error (deg$^2$)", yscale="symlog")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_report(sweep_dir: Path, smoothness_grids=(5, 15, 25)) -> dict[str, Path]:
    """The chapter-3 report of a synergy sweep: smoothness and reconstruction tables (markdown) and
    the Figure 3.5 plot."""
    sweep_dir = Path(sweep_dir)
    rows = collect_metrics(sweep_dir)
    outputs = {"smoothness table": sweep_dir / "smoothness_table.md",
               "reconstruction table": sweep_dir / "reconstruction_table.md"}
    outputs["smoothness table"].write_text(smoothness_table(rows, smoothness_grids) + "\n")
    outputs["reconstruction table"].write_text(reconstruction_table(rows) + "\n")
    outputs["reconstruction plot"] = reconstruction_plot(rows, sweep_dir / "reconstruction_error.png")
    return outputs
