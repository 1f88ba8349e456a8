"""Chapter 5 data generation: prior postures + opposition heuristic, executed in MuJoCo, in shards."""

from __future__ import annotations

import json
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.logging import build_logger
from tensorsyn.runs import atomic_write_text, write_run_record
from tensorsyn.sampling.evaluation import heuristic_baseline
from tensorsyn.sampling.figures import object_pose_figure
from tensorsyn.sampling.generation import generate, merge_shards


@hydra.main(config_path="../conf", config_name="graspgen", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    out_dir = Path(cfg.out_dir) if cfg.out_dir else run_dir / "data"
    hand, objects = instantiate(cfg.hand), instantiate(cfg.objects)
    physics, config = instantiate(cfg.physics), instantiate(cfg.generation)
    metrics: dict = {"out_dir": str(out_dir)}
    prior_data, manifest = load_dataset(cfg.prior_dataset or bundled_dataset_path(hand.name), hand)
    if not cfg.merge_only:
        stats = generate(hand, objects, physics, config, prior_data, out_dir, cfg.seed,
                         shard_index=cfg.shard_index, num_shards=cfg.num_shards, progress=cfg.progress)
        metrics.update(stats)
    if cfg.merge_only or (cfg.merge and cfg.num_shards == 1):  # a sharded job leaves merging to merge_only
        path, _ = merge_shards(hand, out_dir, out_dir / "dataset")
        td, data_manifest = load_dataset(path, hand)
        baseline = heuristic_baseline(td, data_manifest, objects)
        metrics.update(dataset=str(path), grasps=len(td), held=int(td[schema.VERIFIED].sum()), heuristic=baseline)
        figure = object_pose_figure(td[td[schema.VERIFIED]], data_manifest, objects, cfg.figure_object,
                                    run_dir / "figure_5_6_generated_poses.png")
        metrics["figure"] = str(figure) if figure else f"no held grasps on {cfg.figure_object!r}: no figure"
        manifest = data_manifest
    logger = build_logger(cfg.logger, run_dir, "graspgen")
    for name in ("evaluations", "evals_per_second", "grasps", "held"):
        if name in metrics:
            logger.log_scalar(f"graspgen/{name}", float(metrics[name]))
    atomic_write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2))
    write_run_record(run_dir, cfg, manifest, metrics)
    print(json.dumps(metrics, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
