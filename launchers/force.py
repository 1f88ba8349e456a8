"""Chapter 4: the force experiments (conf/force_experiment/) with the tactile controller and baselines."""

from __future__ import annotations

import json

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.control import ForceExperimentRunner
from tensorsyn.control.results import require_valid_episodes
from tensorsyn.data import load_dataset_config, schema
from tensorsyn.runs import start_run
from tensorsyn.synergy import load


@hydra_main("force")
def main(cfg: DictConfig) -> None:
    torch.set_num_threads(1)
    with start_run(cfg, name="force") as run:
        hand = instantiate(cfg.hand)
        td, manifest = load_dataset_config(cfg.data, hand)
        names = ["pick_place"] if cfg.smoke else [n for n in cfg.experiments if not cfg.only or n in cfg.only]
        experiments, props = {n: instantiate(cfg.experiments[n]) for n in names}, instantiate(cfg.props)
        only_props = [cfg.smoke_prop] if cfg.smoke else cfg.only_props
        ForceExperimentRunner.prerequisites(experiments, props, td, manifest, only_props)  # before training and physics
        if cfg.synergy_run:
            model = load(cfg.synergy_run)
        else:
            model = instantiate(cfg.model, hand=hand)
            model.fit(td[td[schema.VERIFIED]] if schema.VERIFIED in td.keys() else td, seed=run.seed, logger=run.logger,
                      progress=False)
            model.save(run.dir / "synergy")
        runner = instantiate(cfg.runner, logger=run.logger, out_dir=run.dir,
                             **({"methods": ["feedback", "open_loop"]} if cfg.smoke else {}))
        rows = runner.run(model, experiments, props, td, manifest, only_props=only_props)
        summary = runner.summary(rows)
        run.finish(summary, manifest)
        require_valid_episodes(rows)  # after the record: an all-invalid run keeps its metrics and ends failed
    print((run.dir / "results.md").read_text())
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
