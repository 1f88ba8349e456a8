"""Aggregate the metrics of a synergy sweep into the thesis' table and figure layouts."""

from __future__ import annotations

import json
import logging
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tensorsyn.runs import finished_runs  # noqa: E402

log = logging.getLogger(__name__)


MSE_HEADER = "reconstruction MSE (deg^2: squared joint errors summed over the joints, mean over grasps)"


def collect_metrics(sweep_dir: Path) -> list[dict]:
    """Every finished run's ``metrics.json`` below ``sweep_dir``; failed runs are skipped with a warning
    naming them; a clear error if there is none."""
    ok, failed = finished_runs(sweep_dir, "metrics.json")
    if failed:
        log.warning("skipping %d failed run(s) (run.json status is not ok): %s", len(failed),
                    ", ".join(str(p.relative_to(sweep_dir)) for p in failed))
    rows = [json.loads((p / "metrics.json").read_text()) for p in ok]
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no finished run with a metrics.json (run launchers/synergy.py --multirun first)")
    return rows


def smoothness_table(rows: list[dict], grids=(5, 15, 25)) -> str:
    """Markdown table of (mean, std) smoothness per model and grid size, 2-D latent runs only."""
    head = "| model | " + " | ".join(f"smoothness N={n} (mean, std; deg)" for n in grids) + f" | {MSE_HEADER} |"
    lines = [head, "|" + "---|" * (len(grids) + 2)]
    for r in sorted((r for r in rows if r.get("latent_dim") == 2), key=lambda r: r["model"]):
        cells = [f"({r[f'smoothness_mean_n{n}']:.1f}, {r[f'smoothness_std_n{n}']:.1f})" for n in grids]
        lines.append(f"| {r['model']} | " + " | ".join(cells) + f" | {r['reconstruction_mse_deg2']:.1f} |")
    return "\n".join(lines)


def reconstruction_table(rows: list[dict]) -> str:
    """Markdown table of reconstruction MSE (deg^2: the squared joint errors summed over the joints,
    averaged over grasps), one row per latent dim, one column per model; the lowest error of each
    row in bold (the numbers behind Figure 3.5)."""
    models = sorted({r["model"] for r in rows})
    cell = {(r["model"], r["latent_dim"]): r["reconstruction_mse_deg2"] for r in rows}
    lines = [f"{MSE_HEADER}:", "", "| latent dim | " + " | ".join(models) + " |", "|" + "---|" * (len(models) + 1)]
    for d in sorted({r["latent_dim"] for r in rows}):
        values = {m: cell[(m, d)] for m in models if (m, d) in cell}
        best = min(values.values())
        fmt = lambda m: "-" if m not in values else (f"**{values[m]:.1f}**" if values[m] == best else f"{values[m]:.1f}")
        lines.append(f"| {d} | " + " | ".join(fmt(m) for m in models) + " |")
    return "\n".join(lines)


def reconstruction_plot(rows: list[dict], path: Path) -> Path:
    """Reconstruction error against latent dimension, one line per model (Figure 3.5); with a single
    latent dimension, one bar per model. Distinct markers and line styles keep overlapping models
    visible; the legend sits outside the axes."""
    by_model = defaultdict(list)
    for r in rows:
        by_model[r["model"]].append((r["latent_dim"], r["reconstruction_mse_deg2"]))
    dims = sorted({d for pts in by_model.values() for d, _ in pts})
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    if len(dims) == 1:
        names = sorted(by_model)
        values = [by_model[m][0][1] for m in names]
        bars = ax.barh(names, values, color="tab:blue")
        ax.bar_label(bars, fmt="%.1f", padding=3, fontsize=8)
        ax.set(xlabel=MSE_HEADER, xlim=(0, max(values) * 1.2))
        ax.invert_yaxis()
        title = f"Reconstruction error, {dims[0]}-D latent space"
    else:
        for k, (name, pts) in enumerate(sorted(by_model.items())):
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="osD^vP*X"[k % 8], ms=4,
                    linestyle=("-", "--", ":", "-.")[k % 4], label=name)
        ax.set(xlabel="latent dimensions", ylabel="reconstruction MSE (deg$^2$)", yscale="log", xticks=dims)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
        title = "Reconstruction error against latent dimensions (thesis Figure 3.5)"
    ax.set_title(f"{title}\n(squared joint errors summed over the joints, averaged over grasps)", fontsize=9)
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
