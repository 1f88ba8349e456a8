"""Run a benchmark (``benchmark=``, ``conf/benchmark/*.yaml``): its launcher calls over hands and seeds,
skipping what a previous run finished; then ``launchers/report.py report=<benchmark>`` writes its page."""

from __future__ import annotations

from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main


@hydra_main("benchmark")
def main(cfg: DictConfig) -> None:
    benchmark = instantiate(cfg.benchmark)
    benchmark.run(cfg.out_dir, dry_run=cfg.dry_run)
    print(f"benchmark dir: {cfg.out_dir}")


if __name__ == "__main__":
    main()
