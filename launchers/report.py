"""Tables and plots from a multirun sweep. ``report=`` picks the chapter's report writer
(``conf/report/*.yaml``: a ``write_report(sweep_dir, **params) -> {name: path}`` callable);
the default is the chapter-3 synergy report (smoothness table, Figure 3.5)."""

from __future__ import annotations

from pathlib import Path

from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main


@hydra_main("report")
def main(cfg: DictConfig) -> None:
    sweep = Path(cfg.sweep_dir)
    if not sweep.is_dir():
        raise FileNotFoundError(f"sweep_dir={sweep}: no such directory")
    outputs = instantiate(cfg.report, sweep_dir=sweep)
    for name, path in outputs.items():
        if Path(path).suffix == ".md":
            print(Path(path).read_text())
    for name, path in outputs.items():
        print(f"{name}: {path}")


if __name__ == "__main__":
    main()
