"""Shared fixtures (the configured Shadow hand, the thesis objects, the grasp physics options) and the
forward-kinematics check every hand's tests use."""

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


def random_postures(hand, n: int, seed: int = 0):
    """[n, n_joints] float64 postures uniform within the MJCF's joint limits."""
    import torch

    from tensorsyn.hands.mjcf import joint_limits

    lim = joint_limits(hand).double()
    g = torch.Generator().manual_seed(seed)
    return lim[:, 0] + torch.rand(n, hand.n_joints, generator=g, dtype=torch.float64) * (lim[:, 1] - lim[:, 0])


def assert_fingertips_match_mujoco(hand, q) -> None:
    """The torch FK's fingertips equal MuJoCo's site positions at each posture of ``q``."""
    import mujoco
    import numpy as np

    from tensorsyn.hands import HandKinematics, hand_model

    fk, model = HandKinematics(hand), hand_model(hand)
    data = mujoco.MjData(model)
    tips = fk.fingertips(q).numpy()
    qadr = model.jnt_qposadr[[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in hand.joints]]
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in hand.fingertips.values()]
    for i in range(len(q)):
        data.qpos[qadr] = q[i].numpy()
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(tips[i], data.site_xpos[sites], atol=1e-6)


def floating_robot(hand, physics_options, quat, position=(0.5, 0.0, 0.5)):
    """The chapter-6 floating base with ``hand`` alone in an arena, reset to ``position`` / ``quat``
    and forwarded: the robot and its physics."""
    import mujoco
    import numpy as np
    from dm_control import mjcf

    from tasks.arm import FloatingRobot
    from tensorsyn.sim.arena import GraspArena

    arena = GraspArena(floor_z=0.0)
    robot = FloatingRobot(arena, hand)
    physics_options.apply_to_mjcf(arena.mjcf_model)
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    robot.bind(physics)
    robot.reset(physics, np.array(position), np.array(quat))
    mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
    return robot, physics


def compose_task_config(tmp_dir: Path, task: str, overrides: list[str]):
    """A primary config with the hand / objects / physics / ``task`` groups, as a launcher composes it."""
    from hydra import compose, initialize_config_dir

    (tmp_dir / "primary.yaml").write_text(
        f"defaults:\n  - hand: shadow\n  - objects: thesis\n  - physics: grasp\n  - task: {task}\n  - _self_\n"
        f"hydra:\n  searchpath: ['file://{CONF}']\n")
    with initialize_config_dir(config_dir=str(tmp_dir), version_base="1.3"):
        return compose("primary", overrides=overrides)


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
