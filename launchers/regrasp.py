"""Thesis 3.2.3: train the synergy models, interpolate regrasp trajectories in their latent spaces
and execute them in MuJoCo with perturbations; success table, box plot, smoothness correlation."""

from __future__ import annotations

import json
import time

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from tensorsyn.cli import hydra_main
from tensorsyn.data import load_dataset_config
from tensorsyn.regrasp import RegraspExecutor, ordered_pairs, require_executions, run_experiment, trajectories
from tensorsyn.regrasp.models import model_metrics, train_models, variants
from tensorsyn.regrasp.report import save_results, summary, write_report
from tensorsyn.runs import start_run


@hydra_main("regrasp")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)  # small models; the physics threads are rollout's
    rg = cfg.regrasp
    with start_run(cfg, name="regrasp") as run:
        hand, objects, physics = instantiate(cfg.hand), instantiate(cfg.objects), instantiate(cfg.physics)
        td, manifest = load_dataset_config(cfg.data, hand)
        grasp_set = instantiate(cfg.grasp_set)
        grasps = td[grasp_set.select(td, manifest)]  # names what the dataset lacks, before training and physics
        hand.role_digit("thumb")  # the pair classes need the hand's `roles.thumb`: a hand without it fails here
        timer = time.perf_counter()
        models = train_models(list(rg.models), cfg.models, hand, td, seed=run.seed, logger=run.logger, progress=cfg.progress,
                              models_from=rg.models_from, fingerprint=manifest.get("fingerprint"))
        metrics_by_model = model_metrics(models, td, hand, tuple(rg.smoothness_grids), cfg.evaluation.joints)
        train_seconds, timer = time.perf_counter() - timer, time.perf_counter()
        pairs = ordered_pairs(len(grasps), OmegaConf.to_container(rg.pairs) if OmegaConf.is_config(rg.pairs) else rg.pairs)
        trajs = trajectories(variants(models, OmegaConf.to_container(rg.condition_shift)), grasps, pairs, rg.steps,
                             rg.anchor)
        with RegraspExecutor(hand, objects[grasp_set.object], physics, instantiate(rg.protocol), nthread=rg.nthread,
                             chunk=rg.chunk) as executor:
            results = run_experiment(executor, grasps, pairs, trajs, rg.runs, run.seed, cfg.progress)
        sim_seconds, executions = time.perf_counter() - timer, int((~results["excluded"]).sum())
        save_results(run.dir, results, metrics_by_model)
        metrics = {"anchor": rg.anchor, "seed": run.seed, "joints": cfg.evaluation.joints,
                   "train_seconds": train_seconds, "simulation_seconds": sim_seconds, "executions": executions,
                   "executions_per_second": executions / sim_seconds, "excluded": int(results["excluded"].sum()),
                   "success_pct": {r["variant"]: r["success_mean"] for r in summary(results, metrics_by_model)}}
        run.finish(metrics, manifest)
        require_executions(results)  # after the record: a run with every execution excluded keeps its metrics, ends failed
        outputs = write_report(run.dir, tuple(rg.smoothness_grids))
    print(outputs["success table"].read_text())
    print(json.dumps({k: v for k, v in metrics.items() if k != "success_pct"}, indent=2))


if __name__ == "__main__":
    main()
