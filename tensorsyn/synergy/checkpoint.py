"""Rebuild a trained synergy model from its run dir in one call (``weights_only`` torch.load)."""

from __future__ import annotations

from pathlib import Path

import torch
from hydra.utils import get_class

from tensorsyn.synergy._io import CHECKPOINT_NAME
from tensorsyn.synergy.base import CHECKPOINT_FORMAT, JointLayout, SynergyModel


def checkpoint_path(run_dir: str | Path) -> Path:
    """``run_dir/model.pt``, or ``run_dir`` itself when it is the checkpoint file."""
    path = Path(run_dir)
    return path if path.is_file() else path / CHECKPOINT_NAME


def load(run_dir: str | Path, hand=None) -> SynergyModel:
    """The trained model saved in ``run_dir``, in eval mode.

    ``hand`` (a HandSpec) is checked against the checkpoint's joint order; without it the model
    keeps the saved hand name and joints. Only SynergyModel subclasses are instantiated.
    """
    path = checkpoint_path(run_dir)
    if not path.is_file():
        raise FileNotFoundError(f"no synergy checkpoint at {path}")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: checkpoint format {payload.get('format')!r}, expected {CHECKPOINT_FORMAT}")
    saved = JointLayout(payload["hand"], tuple(payload["joints"]))
    if hand is not None:
        given = JointLayout.of(hand)
        if given.joints != saved.joints:
            raise ValueError(
                f"{path} was trained on hand {saved.name!r} with joints {list(saved.joints)}, "
                f"which do not match hand {given.name!r} with joints {list(given.joints)}"
            )
        saved = given
    config = dict(payload["config"])
    cls = get_class(config.pop("_target_"))
    if not (isinstance(cls, type) and issubclass(cls, SynergyModel)):
        raise ValueError(f"{path}: {cls!r} is not a synergy model")
    model = cls(saved, **config)
    model._setup(payload["dims"])
    model.load_state_dict(payload["state_dict"])
    return model.eval()
