"""Train and evaluate a task-oriented grasping policy with PPO (thesis chapter 6)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from tensorsyn.logging import build_logger
from tensorsyn.rl import experiment
from tensorsyn.runs import atomic_write_text, write_run_record


@hydra.main(config_path="../conf", config_name="tog", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    setup = experiment.setup(cfg, run_dir)
    if cfg.dry_run:
        report = experiment.dry_run(setup, cfg)
        atomic_write_text(run_dir / "dry_run.json", json.dumps(report, indent=2))
        print(json.dumps(report, indent=2))
        return
    logger = build_logger(cfg.logger, run_dir, "tog")
    start = time.perf_counter()
    metrics = experiment.run(setup, cfg, run_dir, logger)
    metrics["wall_seconds"] = time.perf_counter() - start
    atomic_write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2))
    write_run_record(run_dir, cfg, setup.manifest, metrics)
    print(json.dumps({k: v for k, v in metrics.items() if not isinstance(v, (list, dict))}, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
