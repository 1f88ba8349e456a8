"""Experiment loggers (``conf/logger/{csv,tensorboard,wandb}.yaml``): TorchRL loggers in the run dir.

Every logger writes below the Hydra run directory the caller passes, so a run dir holds its own
metrics. wandb runs offline by default (``wandb sync <run dir>/wandb/offline-run-*`` uploads
later). Note: TorchRL's ``WandbLogger(offline=True)`` sets ``WANDB_MODE`` for the whole process,
so later wandb runs in the same process are offline too.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig
from torchrl.record.loggers import Logger


def build_logger(cfg: DictConfig, run_dir: str | Path, exp_name: str) -> Logger:
    """Instantiate the ``logger`` config with ``log_dir=run_dir`` (wandb: its ``dir``)."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    return hydra.utils.instantiate(cfg, exp_name=exp_name, log_dir=str(run_dir))
