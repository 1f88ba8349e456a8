"""Chapter 5 data generation: prior postures + opposition heuristic, executed in MuJoCo, in shards."""

from __future__ import annotations

import json
from pathlib import Path

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.data import load_dataset, load_dataset_config, schema
from tensorsyn.runs import start_run
from tensorsyn.sampling.evaluation import heuristic_baseline
from tensorsyn.sampling.figures import object_pose_figure
from tensorsyn.sampling.generation import generate, generation_dir, generation_identity, merge_shards


@hydra_main("graspgen")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    with start_run(cfg, name="graspgen") as run:
        hand, objects = instantiate(cfg.hand), instantiate(cfg.objects)
        physics, config = instantiate(cfg.physics), instantiate(cfg.generation)
        prior_data, manifest = load_dataset_config(cfg.data, hand)
        identity = generation_identity(hand, objects, physics, config, prior_data, run.seed)
        out_dir = Path(cfg.out_dir) if cfg.out_dir else generation_dir(cfg.shards_root, identity)
        merging = cfg.merge_only or (cfg.merge and cfg.num_shards == 1)  # a sharded job leaves merging to merge_only
        share = (0, 1) if merging else (cfg.shard_index, cfg.num_shards)  # merging first redoes missing/damaged shards
        metrics: dict = {"out_dir": str(out_dir), **generate(hand, objects, physics, config, prior_data, out_dir, run.seed,
                         shard_index=share[0], num_shards=share[1], progress=cfg.progress)}
        td = None
        if merging:
            path, _ = merge_shards(hand, out_dir, out_dir / "dataset")
            td, manifest = load_dataset(path, hand)
            metrics.update(dataset=str(path), grasps=len(td), held=int(td[schema.VERIFIED].sum()),
                           generated_data=heuristic_baseline(td, manifest, objects))  # after redraw-until-fit: not the heuristic's score
        run.finish(metrics, manifest)
        if td is not None:
            print("figure:", object_pose_figure(td[td[schema.VERIFIED]], manifest, objects, cfg.figure_object,
                                                run.dir / "figure_5_6_generated_poses.png",
                                                title=f"generated hand poses around {cfg.figure_object} (seed {run.seed})"))
    print(json.dumps(metrics, indent=2))


if __name__ == "__main__":
    main()
