"""Chapter 5: train one grasp sampler (``sampler=``) on generated grasps; evaluate it in physics."""

from __future__ import annotations

import json
import time

import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.data import load_dataset_config, schema
from tensorsyn.runs import start_run
from tensorsyn.sampling.evaluation import evaluate_sampler, heuristic_baseline, trained_sides
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.sampling import load_sampler
from tensorsyn.sampling.figures import object_pose_figure
from tensorsyn.sampling.generation import generated_dataset


@hydra_main("sampler")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    with start_run(cfg, name="sampler") as run:
        hand, objects, physics = instantiate(cfg.hand), instantiate(cfg.objects), instantiate(cfg.physics)
        generation, (prior, _) = instantiate(cfg.generation), load_dataset_config(cfg.data, hand)
        td, manifest, _ = generated_dataset(hand, objects, physics, generation, prior, cfg.data_seed,
                                            root=cfg.shards_root, data_dir=cfg.data_dir, progress=cfg.progress)
        train = td[td[schema.VERIFIED]]
        types = [t for t, n in zip(manifest["grasp_types"], train[schema.GRASP_TYPE].sum(0).tolist()) if n > 0]
        start = time.perf_counter()
        if cfg.trained:  # evaluate a trained sampler again, with this config's test-time offsets
            sampler = load_sampler(cfg.trained, hand)
            sampler.test_offsets = {k: float(v) for k, v in cfg.sampler.test_offsets.items()}
        else:
            sampler = instantiate(cfg.sampler, hand=hand)
            sampler.fit(train, manifest["objects"], types, seed=run.seed, logger=run.logger, progress=cfg.progress)
        metrics = {"sampler": HydraConfig.get().runtime.choices.sampler, "rotation_head": sampler.rotation_head,
                   "train_seconds": time.perf_counter() - start, "n_train": len(train), "n_generated": len(td),
                   "per_cell": generation.per_cell, "eval_per_cell": cfg.eval_per_cell,
                   "test_offsets": sampler.test_offsets, "trained": cfg.trained}
        sampler.save(run.dir)
        with GraspExecutor(hand, physics, generation.execution) as executor:
            start = time.perf_counter()
            success, grasps = evaluate_sampler(sampler, executor, objects, cfg.eval_per_cell, run.seed,
                                               covered=trained_sides(train, manifest["objects"], manifest["grasp_types"]))
        metrics.update(eval_seconds=time.perf_counter() - start, success=success,
                       heuristic=heuristic_baseline(td, manifest, objects))
        run.finish(metrics, manifest)
        object_pose_figure(grasps, manifest, objects, cfg.figure_object, run.dir / "sampled_poses.png",
                           title=f"sampled hand poses around {cfg.figure_object} ({metrics['sampler']})")
    print(json.dumps({k: metrics[k] for k in ("sampler", "rotation_head", "n_train", "train_seconds", "eval_seconds")}, indent=2))
    print(f"success: {success['average']:.1f}% {success['per_shape']}  heuristic: {metrics['heuristic']['average']:.1f}%")
    print(f"run dir: {run.dir}")


if __name__ == "__main__":
    main()
