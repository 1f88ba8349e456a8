"""Thesis 3.2.3: train the synergy models, interpolate regrasp trajectories in their latent spaces
and execute them in MuJoCo with perturbations; success table, box plot, smoothness correlation."""

from __future__ import annotations

import json
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.logging import build_logger
from tensorsyn.regrasp import RegraspExecutor, ordered_pairs, run_experiment, select_grasps, trajectories
from tensorsyn.regrasp.models import model_metrics, train_models, variants
from tensorsyn.regrasp.report import save_results, write_report
from tensorsyn.runs import write_run_record


@hydra.main(config_path="../conf", config_name="regrasp", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)  # small models; the physics threads are rollout's
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    rg = cfg.regrasp
    hand, objects, physics = instantiate(cfg.hand), instantiate(cfg.objects), instantiate(cfg.physics)
    td, manifest = load_dataset(cfg.dataset or bundled_dataset_path(hand.name), hand)
    if schema.VERIFIED in td.keys():
        td = td[td[schema.VERIFIED]]
    logger = build_logger(cfg.logger, run_dir, "regrasp")
    timer = time.perf_counter()
    models = train_models(list(rg.models), cfg.models, hand, td, seed=cfg.seed, logger=logger, progress=cfg.progress)
    metrics_by_model = model_metrics(models, td, tuple(rg.smoothness_grids))
    train_seconds = time.perf_counter() - timer
    grasps = td[select_grasps(td, manifest, rg.object, rg.side, rg.n_grasps)]
    pairs_cfg = OmegaConf.to_container(rg.pairs) if OmegaConf.is_config(rg.pairs) else rg.pairs
    pairs = ordered_pairs(rg.n_grasps, pairs_cfg)
    trajs = trajectories(variants(models, OmegaConf.to_container(rg.condition_shift)), grasps, pairs, rg.steps)
    timer = time.perf_counter()
    with RegraspExecutor(hand, objects[rg.object], physics, instantiate(rg.protocol), list(rg.hand_quat),
                         nthread=rg.nthread, chunk=rg.chunk) as executor:
        results = run_experiment(executor, grasps, pairs, trajs, rg.runs, cfg.seed, cfg.progress)
    sim_seconds = time.perf_counter() - timer
    save_results(run_dir, results, metrics_by_model)
    outputs = write_report(run_dir, tuple(rg.smoothness_grids))
    summary = json.loads((run_dir / "regrasp_summary.json").read_text())
    executions = int((~results["excluded"]).sum())
    metrics = {"train_seconds": train_seconds, "simulation_seconds": sim_seconds, "executions": executions,
               "executions_per_second": executions / sim_seconds, "excluded": int(results["excluded"].sum()),
               **{f"success_pct/{r['variant']}": r["success_mean"] for r in summary["rows"]}}
    for name, value in metrics.items():
        logger.log_scalar(f"regrasp/{name}", value)
    write_run_record(run_dir, cfg, manifest, metrics)
    print(Path(outputs["success table"]).read_text())
    print(json.dumps({k: v for k, v in metrics.items() if "/" not in k}, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
