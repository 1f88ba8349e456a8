"""Shared fixtures: the configured Shadow hand, the thesis objects, the grasp physics options."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")  # offscreen rendering on CPU machines
os.environ.setdefault("WANDB_MODE", "offline")

from pathlib import Path

import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

CONF = Path(__file__).resolve().parents[1] / "conf"


def load_conf(group: str, name: str):
    return instantiate(OmegaConf.load(CONF / group / f"{name}.yaml"))


@pytest.fixture(scope="module")
def one_thread():
    """Small models and timings: one torch thread is faster here and reproducible."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="session")
def shadow():
    return load_conf("hand", "shadow")


@pytest.fixture(scope="session")
def thesis_objects():
    return load_conf("objects", "thesis")


@pytest.fixture(scope="session")
def grasp_physics():
    return load_conf("physics", "grasp")
