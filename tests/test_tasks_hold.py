"""The hold task through Hydra, composer and TorchRL: specs, seeding, observables, termination."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import hydra
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from tasks.torchrl_env import make_torchrl_env
from tensorsyn.hands import HandKinematics
from tests.conftest import compose_task_config


@pytest.fixture(scope="module")
def cfg(tmp_path_factory):
    """A primary config with the hand / objects / physics / task groups, as a launcher has."""
    return compose_task_config(tmp_path_factory.mktemp("conf"), "hold", ["task.time_limit=0.4"])


@pytest.fixture(scope="module")
def env(cfg):
    return make_torchrl_env(hydra.utils.instantiate(cfg.task))


def test_check_env_specs(env):
    check_env_specs(env)
    assert env.action_spec.dtype == torch.float32
    lo, hi = env.base_env._env.task.scene.ctrl_range.T
    np.testing.assert_allclose(env.action_spec.space.low, lo, rtol=1e-6)
    np.testing.assert_allclose(env.action_spec.space.high, hi, rtol=1e-6)


def test_seeding_is_reproducible(env):
    def first_obs(seed):
        env.set_seed(seed)
        return env.reset()["object_position"]

    a, b, c = first_obs(3), first_obs(3), first_obs(4)
    torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert not torch.allclose(a, c)


def test_holding_the_grasp_keeps_the_object(env, cfg):
    task = env.base_env._env.task
    hold = torch.as_tensor(task.scene.posture_to_ctrl(task.posture)[task.scene.actuator_ids], dtype=torch.float32)
    td = env.rollout(100, policy=lambda td: td.set("action", hold), break_when_any_done=True)
    assert td.shape[0] == round(cfg.task.time_limit / (cfg.task.task.n_substeps * cfg.physics.timestep))
    assert td["next", "truncated"][-1].item() and not td["next", "terminated"].any()
    assert td["next", "reward"].min().item() > -0.005  # drift under 5 mm
    # Fingertip observable is the kinematics of the joint observable, in the hand frame.
    obs = td["next"][-1]
    tips = HandKinematics(task.scene.hand).fingertips(obs["shadow/joint_positions"].double())
    torch.testing.assert_close(obs["shadow/fingertip_positions"].double(), tips, atol=1e-6, rtol=0)


def test_opening_the_hand_drops_the_object(env):
    low = env.action_spec.space.low
    td = env.rollout(100, policy=lambda td: td.set("action", low.clone()), break_when_any_done=True)
    assert td["next", "terminated"][-1].item()
