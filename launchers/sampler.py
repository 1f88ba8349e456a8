"""Chapter 5: train one grasp sampler (``sampler=``) on generated grasps; evaluate it in physics."""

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
from tensorsyn.sampling.evaluation import evaluate_sampler, heuristic_baseline
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.sampling.figures import object_pose_figure
from tensorsyn.sampling.generation import generate, merge_shards


@hydra.main(config_path="../conf", config_name="sampler", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    hand, objects, physics = instantiate(cfg.hand), instantiate(cfg.objects), instantiate(cfg.physics)
    generation = instantiate(cfg.generation)
    data_dir = Path(cfg.data_dir)
    if not (data_dir / "dataset" / "manifest.json").is_file():
        prior, _ = load_dataset(cfg.prior_dataset or bundled_dataset_path(hand.name), hand)
        generate(hand, objects, physics, generation, prior, data_dir, cfg.data_seed, progress=cfg.progress)
        merge_shards(hand, data_dir, data_dir / "dataset")
    td, manifest = load_dataset(data_dir / "dataset", hand)
    train = td[td[schema.VERIFIED]]
    types = [t for t, n in zip(manifest["grasp_types"], train[schema.GRASP_TYPE].sum(0).tolist()) if n > 0]
    sampler = instantiate(cfg.sampler, hand=hand)
    logger = build_logger(cfg.logger, run_dir, "sampler")
    start = time.perf_counter()
    sampler.fit(train, manifest["objects"], types, seed=cfg.seed, logger=logger, progress=cfg.progress)
    metrics = {"sampler": HydraConfig.get().runtime.choices.sampler, "rotation_head": sampler.rotation_head,
               "train_seconds": time.perf_counter() - start, "n_train": len(train), "n_generated": len(td)}
    sampler.save(run_dir)
    with GraspExecutor(hand, physics, generation.execution) as executor:
        start = time.perf_counter()
        success, grasps = evaluate_sampler(sampler, executor, objects, cfg.eval_per_cell, cfg.seed)
        metrics["eval_seconds"] = time.perf_counter() - start
    metrics["success"] = success
    metrics["heuristic"] = heuristic_baseline(td, manifest, objects)
    logger.log_scalar("eval/success_average", success["average"])
    for shape, value in success["per_shape"].items():
        logger.log_scalar(f"eval/success_{shape}", value)
    object_pose_figure(grasps, manifest, objects, cfg.figure_object, run_dir / "sampled_poses.png",
                       title=f"sampled hand poses around {cfg.figure_object} ({metrics['sampler']})")
    atomic_write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2))
    write_run_record(run_dir, cfg, manifest, metrics)
    print(json.dumps({k: metrics[k] for k in ("sampler", "rotation_head", "n_train", "train_seconds", "eval_seconds")}, indent=2))
    print(f"success: {success['average']:.1f}% {success['per_shape']}  heuristic: {metrics['heuristic']['average']:.1f}%")
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
