"""Rebuild a trained synergy model from its run dir in one call (``weights_only`` torch.load)."""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from tensorsyn.synergy._io import CHECKPOINT_NAME
from tensorsyn.synergy.base import CHECKPOINT_FORMAT, JointLayout, SynergyModel


def checkpoint_path(run_dir: str | Path) -> Path:
    """``run_dir/model.pt``, or ``run_dir`` itself when it is the checkpoint file."""
    path = Path(run_dir)
    return path if path.is_file() else path / CHECKPOINT_NAME


def synergy_classes() -> dict[str, type[SynergyModel]]:
    """``module.Class`` (as a checkpoint's ``_target_`` names it, or as in ``conf/model``) -> class, for
    every SynergyModel subclass already imported: the only targets :func:`load` instantiates."""
    out, todo = {}, list(SynergyModel.__subclasses__())
    while todo:
        cls = todo.pop()
        todo += cls.__subclasses__()
        out[f"{cls.__module__}.{cls.__qualname__}"] = cls
        public = cls.__module__.rsplit(".", 1)[0]  # tensorsyn.synergy.pca.PCA is also tensorsyn.synergy.PCA
        if getattr(sys.modules.get(public), cls.__name__, None) is cls:  # sys.modules: never an import
            out[f"{public}.{cls.__name__}"] = cls
    return out


def load(run_dir: str | Path, hand=None) -> SynergyModel:
    """The trained model saved in ``run_dir``, in eval mode.

    ``hand`` (a HandSpec) is checked against the checkpoint's joint order; without it the model
    keeps the saved hand name and joints. Only SynergyModel subclasses are instantiated, and the
    checkpoint's ``_target_`` is checked by name before anything is imported (a module's import side
    effects never run): a model class of one's own is imported before calling ``load``.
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
    target, allowed = config.pop("_target_"), synergy_classes()
    if target not in allowed:
        raise ValueError(f"{path}: _target_ {target!r} is not a synergy model; allowed (imported SynergyModel "
                         f"classes): {', '.join(sorted(allowed))}")
    cls = allowed[target]
    model = cls(saved, **config)
    model._setup(payload["dims"])
    model.load_state_dict(payload["state_dict"])
    return model.eval()
