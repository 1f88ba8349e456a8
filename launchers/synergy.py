"""Train one synergy model (``model=``) on the grasp dataset and run the Chapter 3 evaluation."""

from __future__ import annotations

import json
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.logging import build_logger
from tensorsyn.runs import atomic_write_text, write_run_record
from tensorsyn.synergy.evaluation import decoded_grid, evaluate, latent_scatter


@hydra.main(config_path="../conf", config_name="synergy", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)  # small models: one thread is faster and reproducible
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    hand = instantiate(cfg.hand)
    td, manifest = load_dataset(cfg.dataset or bundled_dataset_path(hand.name), hand)
    if schema.VERIFIED in td.keys():
        td = td[td[schema.VERIFIED]]
    model = instantiate(cfg.model, hand=hand)
    logger = build_logger(cfg.logger, run_dir, "synergy")
    start = time.perf_counter()
    model.fit(td, seed=cfg.seed, logger=logger, progress=cfg.progress)
    metrics = {"train_seconds": time.perf_counter() - start, "latent_dim": model.latent_dim, "n_grasps": len(td)}
    model.save(run_dir)
    metrics.update(evaluate(model, td, cfg.smoothness_grids))
    for name, value in metrics.items():
        logger.log_scalar(f"eval/{name}", value)
    if cfg.figures and model.latent_dim == 2:
        from tasks.render import render_postures

        latent_scatter(model, td, manifest["grasp_types"], run_dir / "latent_scatter.png")
        decoded_grid(model, td, lambda q: render_postures(hand, q), run_dir / "decoded_grid.png")
    atomic_write_text(run_dir / "metrics.json", json.dumps({"model": model.name, **metrics}, indent=2))
    write_run_record(run_dir, cfg, manifest, metrics)
    print(json.dumps({"model": model.name, **metrics}, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
