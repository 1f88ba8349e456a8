"""Train and evaluate a task-oriented grasping policy with PPO (thesis chapter 6)."""

from __future__ import annotations

import json
import time

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.rl.experiment import Evaluation, TogExperiment, Training
from tensorsyn.runs import atomic_write_text, start_run


@hydra_main("tog")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    with start_run(cfg, name="tog") as run:
        exp = TogExperiment(hand=instantiate(cfg.hand), physics=instantiate(cfg.physics), env=instantiate(cfg.task),
                            action=instantiate(cfg.action), policy=instantiate(cfg.policy), ppo=instantiate(cfg.ppo),
                            collector=instantiate(cfg.collector), retarget=instantiate(cfg.retarget, _partial_=True),
                            grasps=instantiate(cfg.grasps), tools=list(cfg.task.task.tools),
                            episode_steps=cfg.task.episode_steps, train=Training(**cfg.train), eval=Evaluation(**cfg.eval),
                            seed=run.seed, progress=cfg.progress)
        exp.setup(run.dir)
        if cfg.dry_run:
            report = exp.dry_run()
            atomic_write_text(run.dir / "dry_run.json", json.dumps(report, indent=2))
            run.finish({"dry_run": report}, exp.manifest)
            print(json.dumps(report, indent=2))
            return
        start = time.perf_counter()
        metrics = exp.run(run.dir, run.logger)
        metrics["wall_seconds"] = time.perf_counter() - start
        run.finish(metrics, exp.manifest)
        print(json.dumps({k: v for k, v in metrics.items() if not isinstance(v, (list, dict))}, indent=2))


if __name__ == "__main__":
    main()
