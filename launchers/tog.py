"""Train and evaluate a task-oriented grasping policy with PPO (thesis chapter 6)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.logging import build_logger
from tensorsyn.rl.experiment import Evaluation, TogExperiment, Training
from tensorsyn.runs import atomic_write_text, write_run_record


@hydra.main(config_path="../conf", config_name="tog", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    exp = TogExperiment(hand=instantiate(cfg.hand), physics=instantiate(cfg.physics), env=instantiate(cfg.task),
                        action=instantiate(cfg.action), policy=instantiate(cfg.policy), ppo=instantiate(cfg.ppo),
                        collector=instantiate(cfg.collector), retarget=instantiate(cfg.retarget, _partial_=True),
                        grasps=instantiate(cfg.grasps), tools=list(cfg.task.task.tools), episode_steps=cfg.task.episode_steps,
                        train=Training(**cfg.train), eval=Evaluation(**cfg.eval), seed=cfg.seed, progress=cfg.progress)
    exp.setup(run_dir)
    if cfg.dry_run:
        report = exp.dry_run()
        atomic_write_text(run_dir / "dry_run.json", json.dumps(report, indent=2))
        print(json.dumps(report, indent=2))
        return
    start = time.perf_counter()
    metrics = exp.run(run_dir, build_logger(cfg.logger, run_dir, "tog"))
    metrics["wall_seconds"] = time.perf_counter() - start
    atomic_write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2))
    write_run_record(run_dir, cfg, exp.manifest, metrics)
    print(json.dumps({k: v for k, v in metrics.items() if not isinstance(v, (list, dict))}, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
