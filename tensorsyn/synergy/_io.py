"""Atomic checkpoint writes: a crash mid-save never leaves a truncated ``model.pt`` behind."""

from __future__ import annotations

from pathlib import Path

import torch

from tensorsyn.runs import atomic_write

CHECKPOINT_NAME = "model.pt"


def atomic_torch_save(obj, path: str | Path) -> Path:
    """``torch.save`` through :func:`tensorsyn.runs.atomic_write`."""
    return atomic_write(path, lambda f: torch.save(obj, f))
