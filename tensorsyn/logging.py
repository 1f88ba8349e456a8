"""Experiment loggers (``conf/logger/{csv,tensorboard,wandb}.yaml``): TorchRL loggers in the run dir.

Every logger writes below the Hydra run directory the caller passes, so a run dir holds its own
metrics. One Hydra job is one logger run: :func:`tensorsyn.runs.start_run` opens it and
:meth:`~tensorsyn.runs.Run.finish` closes it, so a multirun in one process (Hydra's default
launcher) or in a pool gives one dashboard run per job. wandb runs offline by default
(``wandb sync <run dir>/wandb/offline-run-*`` uploads later); each run is named from the job's
overrides, grouped by sweep, and holds the full composed config.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf
from torchrl.record.loggers import Logger
from torchrl.record.loggers.wandb import WandbLogger


def job_identity(cfg: DictConfig, name: str, job: dict[str, Any]) -> dict[str, Any]:
    """A job's dashboard identity: ``name`` (the experiment and its overrides, ``synergy:model=pca,...``),
    ``group`` (the sweep: ``<job name>/<sweep dir name>``, null for a single run) and ``config``
    (the full composed config, resolved)."""
    overrides = [o for o in job.get("overrides", []) if not o.lstrip("+~").startswith(("hydra", "logger"))]
    sweep = job.get("sweep_dir")
    return {"name": f"{name}:{','.join(overrides)}" if overrides else name,
            "group": f"{job.get('job_name', name)}/{Path(sweep).name}" if sweep else None,
            "config": OmegaConf.to_container(cfg, resolve=True)}


class WandbJobLogger(WandbLogger):
    """TorchRL's :class:`WandbLogger` as one wandb run per job: named and grouped by ``job``
    (:func:`job_identity`), the composed config as the run config, a previous run in the same process
    finished rather than reused (wandb's default returns the active run, so later jobs' metrics would
    land in the first job's run)."""

    def __init__(self, exp_name: str, log_dir: str, job: dict[str, Any] | None = None, **kwargs: Any) -> None:
        job = job or {"name": exp_name, "group": None, "config": {}}
        super().__init__(exp_name, save_dir=log_dir, name=job["name"], group=job["group"], job_type=exp_name,
                         config=job["config"], reinit="finish_previous", **kwargs)


def build_logger(cfg: DictConfig, run_dir: str | Path, exp_name: str, job: dict[str, Any] | None = None) -> Logger:
    """Instantiate the ``logger`` config with ``log_dir=run_dir`` (wandb: its ``dir``); ``job``
    (:func:`job_identity`) goes to loggers that take it."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    takes_job = "job" in inspect.signature(hydra.utils.get_class(cfg._target_).__init__).parameters
    make = hydra.utils.instantiate(cfg, _partial_=True)  # job holds the composed config: never instantiate it
    return make(exp_name=exp_name, log_dir=str(run_dir), **({"job": job} if takes_job else {}))
