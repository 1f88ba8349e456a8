"""Tables and plots from a synergy sweep: reconstruction error vs latent dim (Figure 3.5) and the
smoothness table (Tables 3.1/3.2), from the ``metrics.json`` of every run under ``sweep_dir``."""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from tensorsyn.synergy.report import collect_metrics, reconstruction_plot, smoothness_table


@hydra.main(config_path="../conf", config_name="report", version_base="1.3")
def main(cfg: DictConfig) -> None:
    sweep = Path(cfg.sweep_dir)
    rows = collect_metrics(sweep)
    table = smoothness_table(rows, cfg.smoothness_grids)
    (sweep / "smoothness_table.md").write_text(table + "\n")
    print(table)
    plot = reconstruction_plot(rows, sweep / "reconstruction_error.png")
    print(f"reconstruction plot: {plot}\nsmoothness table: {sweep / 'smoothness_table.md'}")


if __name__ == "__main__":
    main()
