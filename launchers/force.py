"""Chapter 4: run the force experiments (conf/task/force_*.yaml) with the tactile controller and baselines."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from tasks.force import ForceTask, force_environment
from tasks.force_episode import run_episode
from tasks.person import Person
from tensorsyn.control import SynergyForcePolicy
from tensorsyn.control.calibration import recorded_grasp
from tensorsyn.control.plots import plot_signals
from tensorsyn.control.results import results_table, success_and_drop_rates
from tensorsyn.data import load_dataset_config, schema
from tensorsyn.logging import build_logger
from tensorsyn.runs import atomic_write_text, write_run_record
from tensorsyn.synergy import load

def _synergy(cfg, hand, td, run_dir, logger):
    if cfg.synergy_run:
        return load(cfg.synergy_run)
    model = instantiate(cfg.model, hand=hand)
    model.fit(td[td[schema.VERIFIED]] if schema.VERIFIED in td.keys() else td, seed=cfg.seed, logger=logger, progress=False)
    model.save(run_dir / "synergy")
    return model


@hydra.main(config_path="../conf", config_name="force", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    hand, physics, props = instantiate(cfg.hand), instantiate(cfg.physics), instantiate(cfg.props)
    td, manifest = load_dataset_config(cfg.data, hand)
    logger = build_logger(cfg.logger, run_dir, "force")
    model = _synergy(cfg, hand, td, run_dir, logger)
    experiments = {name: instantiate(c) for name, c in cfg.experiments.items() if not cfg.only or name in cfg.only}
    methods = list(cfg.methods)
    if cfg.smoke:
        experiments = {"pick_place": experiments.get("pick_place") or instantiate(cfg.experiments.pick_place)}
        experiments["pick_place"].props = [cfg.smoke_prop]
        methods = ["feedback", "open_loop"]
    jobs = [(e, p, m) for e in experiments.values() for p in e.props for m in methods]
    rows, start = [], time.perf_counter()
    for exp, prop, method in tqdm(jobs, desc="force episodes"):
        obj = props[prop]
        task = ForceTask(hand, obj, physics, exp, sensor_tips=list(cfg.sensor.tips), noise_std=cfg.sensor.noise_std,
                         person=Person(), control_timestep=cfg.control_timestep,
                         actuator_scale=cfg.actuator_scale, sensor_frame=cfg.sensor.frame, condim=cfg.condim,
                         robot=instantiate(cfg.robot) if cfg.get("robot") else None, base_offset=cfg.robot_base_offset)
        env = force_environment(task, cfg.seed)
        controller = None
        if method != "open_loop":
            ctrl_cfg = OmegaConf.merge(cfg.controller, {"release": cfg.controller.release and method == "feedback"})
            controller = instantiate(ctrl_cfg)(n_tips=len(cfg.sensor.tips), tips=task.grasp_tips, g_min=0.0, g_max=1.0)
        policy = SynergyForcePolicy(model, controller, exp.grasp_type, hand.grasp_type_names, on_fault=cfg.controller.on_fault,
                                    aperture=hand if cfg.aperture else None)
        recorded = recorded_grasp(td, manifest, exp.grasp_type, obj)
        signals, metrics = run_episode(env, policy, method, recorded, seed=cfg.seed, latent=cfg.latent,
                                       **OmegaConf.to_container(cfg.episode))
        tag = f"{exp.name}/{prop}/{method}"
        for k in range(len(signals["time"])):
            for key in ("f_n", "f_n_filtered", "f_t_filtered", "f_low", "f_high", "grasp_size", "state", "slip_mm"):
                if math.isfinite(signals[key][k]):
                    logger.log_scalar(f"{tag}/{key}", float(signals[key][k]), step=k)
        for key, value in metrics.items():
            logger.log_scalar(f"{tag}/metric/{key}", float(value), step=0)
        if task.robot is not None:  # how well the arm followed the waypoints (the welded wrist: < 1 mm)
            metrics.update(task.tracking_error())
        row = {"experiment": exp.name, "prop": prop, "method": method, **metrics}
        if cfg.plots:
            row["plot"] = str(plot_signals(signals, run_dir / "plots" / f"{exp.name}_{prop}_{method}.png",
                                           f"{exp.name} / {prop} ({obj.mass * 1000:.0f} g) / {method}"))
        rows.append(row)
    wall = time.perf_counter() - start
    table = results_table(rows)
    atomic_write_text(run_dir / "results.md", table)
    atomic_write_text(run_dir / "results.json", json.dumps(rows, indent=2))
    summary = {"episodes": len(rows), "wall_seconds": wall, **success_and_drop_rates(rows, methods)}
    for key, value in summary.items():
        logger.log_scalar(f"summary/{key}", float(value))
    write_run_record(run_dir, cfg, manifest, summary)
    print(table)
    print(json.dumps(summary, indent=2))
    print(f"run dir: {run_dir}")


if __name__ == "__main__":
    main()
