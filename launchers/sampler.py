"""Chapter 5: train one grasp sampler (``sampler=``) on generated grasps; evaluate it and the heuristic
in physics on the same draws (tensorsyn/sampling/evaluation.py)."""

from __future__ import annotations

import json
import time

import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from tensorsyn.cli import hydra_main
from tensorsyn.data import load_dataset_config, schema
from tensorsyn.runs import start_run
from tensorsyn.sampling import load_sampler
from tensorsyn.sampling.evaluation import evaluate_against_heuristic, trained_types
from tensorsyn.sampling.figures import object_pose_figure
from tensorsyn.sampling.generation import generated_dataset
from tensorsyn.sampling.sampler import check_offsets


@hydra_main("sampler")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    with start_run(cfg, name="sampler") as run:
        hand, objects, physics = instantiate(cfg.hand), instantiate(cfg.objects), instantiate(cfg.physics)
        generation, (prior_data, _) = instantiate(cfg.generation), load_dataset_config(cfg.data, hand)
        td, manifest, data_path = generated_dataset(hand, objects, physics, generation, prior_data, cfg.data_seed,
                                                    root=cfg.shards_root, data_dir=cfg.data_dir, progress=cfg.progress)
        train = td[td[schema.VERIFIED]]
        types = trained_types(train, manifest["grasp_types"])
        offsets = OmegaConf.to_container(cfg.sampler.test_offsets) if OmegaConf.is_config(cfg.sampler.test_offsets) \
            else cfg.sampler.test_offsets
        start = time.perf_counter()
        if cfg.trained:  # evaluate a trained sampler again, with this config's test-time offsets
            sampler = load_sampler(cfg.trained, hand)
            sampler.test_offsets = check_offsets(offsets)
        else:
            sampler = instantiate(cfg.sampler, hand=hand)
            sampler.fit(train, manifest["objects"], types, seed=run.seed, logger=run.logger, progress=cfg.progress)
        metrics = {"sampler": HydraConfig.get().runtime.choices.sampler, "rotation_head": sampler.rotation_head,
                   "seed": run.seed, "eval_seed": cfg.eval_seed, "data_seed": cfg.data_seed,
                   "train_seconds": time.perf_counter() - start, "n_train": len(train), "n_generated": len(td),
                   "per_cell": generation.per_cell, "eval_per_cell": cfg.eval_per_cell,
                   "spin": generation.heuristic.spin, "data_dir": str(data_path.parent),
                   "test_offsets": sampler.test_offsets, "data_offsets": sampler.info["data_offsets"],
                   "trained": cfg.trained,
                   "rotation_stage": sampler.rotation_diagnosis(train, torch.Generator().manual_seed(cfg.eval_seed))}
        sampler.save(run.dir)
        evaluation, grasps = evaluate_against_heuristic(
            sampler, hand, physics, objects, generation, td, manifest, data_path.parent, prior_data,
            per_cell=cfg.eval_per_cell, eval_seed=cfg.eval_seed, seed=run.seed, also_offsets=cfg.also_offsets)
        metrics.update(evaluation)
        run.finish(metrics, manifest)
        object_pose_figure(grasps, manifest, objects, cfg.figure_object, run.dir / "sampled_poses.png",
                           title=f"sampled hand poses around {cfg.figure_object} "
                                 f"({metrics['sampler']}/{metrics['rotation_head']}, seed {run.seed})")
    print(json.dumps({k: metrics[k] for k in ("sampler", "rotation_head", "seed", "n_train", "train_seconds",
                                               "eval_seconds")}, indent=2))
    success = metrics["success"]
    print(f"success: {success['average']:.1f}% {success['per_shape']}  heuristic (same draws): "
          f"{metrics['heuristic']['average']:.1f}%  "
          + "  ".join(f"offsets={k}: {t['average']:.1f}%" for k, t in metrics["offset_variants"].items()))


if __name__ == "__main__":
    main()
