"""Train one synergy model (``model=``) on the grasp dataset and run the Chapter 3 evaluation."""

from __future__ import annotations

import json
import time

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.data import load_dataset_config
from tensorsyn.runs import start_run
from tensorsyn.synergy.evaluation import decoded_grid, evaluate, latent_scatter


@hydra_main("synergy")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)  # small models: one thread is faster and reproducible
    with start_run(cfg, name="synergy") as run:
        hand = instantiate(cfg.hand)
        td, manifest = load_dataset_config(cfg.data, hand)
        model = instantiate(cfg.model, hand=hand)
        start = time.perf_counter()
        model.fit(td, seed=run.seed, logger=run.logger, progress=cfg.progress)
        metrics = {"model": model.name, "train_seconds": time.perf_counter() - start,
                   "latent_dim": model.latent_dim, "n_grasps": len(td), "seed": run.seed}
        model.save(run.dir)
        metrics.update(evaluate(model, td, hand, cfg.smoothness_grids, cfg.evaluation.joints))
        run.finish(metrics, manifest)
        print(json.dumps(metrics, indent=2))
        if cfg.figures and model.latent_dim == 2:
            from tasks.render import render_postures

            latent_scatter(model, td, manifest["grasp_types"], run.dir / "latent_scatter.png", seed=run.seed)
            decoded_grid(model, td, lambda q: render_postures(hand, q), run.dir / "decoded_grid.png", manifest["grasp_types"],
                         seed=run.seed)


if __name__ == "__main__":
    main()
