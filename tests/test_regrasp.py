"""Regrasp protocol in physics: holding the start posture succeeds, opening the hand fails, recorded
seeds replay exactly, and the composer task passes TorchRL's spec check."""

import hydra
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from tasks.torchrl_env import make_torchrl_env
from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.regrasp import RegraspConfig, RegraspExecutor, ordered_pairs, run_experiment, select_grasps
from tensorsyn.regrasp.experiment import replay
from tensorsyn.regrasp.protocol import control_schedule, ramp
from tests.conftest import compose_task_config

STEPS = 10


@pytest.fixture(scope="module")
def grasps(shadow):
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    return td[select_grasps(td, manifest, "box_large", "x", 16)]


@pytest.fixture(scope="module")
def executor(shadow, thesis_objects, grasp_physics):
    # Short phases keep the test fast; the protocol is the experiment's.
    cfg = RegraspConfig(steps_per_waypoint=20, settle_time=0.3, hold_time=0.5)
    with RegraspExecutor(shadow, thesis_objects["box_large"], grasp_physics, cfg, nthread=2) as ex:
        yield ex


def _held_starts(executor, grasps, n=4, runs=2):
    """Those of the first ``n`` grasps whose start grasp settles in each of ``runs`` runs (seed 0)."""
    pairs = np.array([[i, i + 1] for i in range(n)])
    keep = grasps[schema.POSTURE][:n].double().numpy()[:, None].repeat(STEPS, 1)
    res = run_experiment(executor, grasps, pairs, {"keep": keep}, runs, seed=0, progress=False)
    held = res["settle_held"].reshape(-1, runs).all(1)
    return res["settle_start"].reshape(-1, runs)[:, 0][held]


def test_control_schedule_ramps_through_waypoints():
    start, wps = np.zeros(2), np.array([[1.0, 2.0], [3.0, 2.0]])
    c = control_schedule(start, wps, 4, 3)
    assert c.shape == (4 * 2 + 3, 2)
    np.testing.assert_allclose(c[3], wps[0])
    np.testing.assert_allclose(c[1], [0.5, 1.0])
    np.testing.assert_allclose(c[-3:], np.repeat(wps[-1:], 3, 0))
    np.testing.assert_allclose(ramp(np.zeros(1), np.ones(1), 2), [[0.5], [1.0]])


def test_keeping_the_start_posture_succeeds_and_opening_the_hand_fails(executor, grasps):
    held = _held_starts(executor, grasps)
    assert len(held) >= 2, "the bundled dataset's start grasps should mostly hold"
    starts = held[:2]
    keep = grasps[schema.POSTURE][torch.as_tensor(starts)].double().numpy()[:, None].repeat(STEPS, 1)
    opened = keep.copy()
    opened[:, STEPS // 2:] = 0.0  # every joint straight from the middle of the trajectory: hand fully open
    pairs = np.stack([starts, (starts + 1) % len(grasps)], 1)
    out = run_experiment(executor, grasps, pairs, {"keep": keep, "open": opened}, runs=2, seed=0, progress=False)
    keep_rows, open_rows = out["variant"] == 0, out["variant"] == 1
    assert not out["excluded"].any()
    assert out["success"][keep_rows].all(), out["drift"][keep_rows]
    assert out["drift"][keep_rows].max() < 0.01
    assert not out["success"][open_rows].any()
    assert not out["contacts_ok"][open_rows].any()
    assert out["drift"][open_rows].min() > 0.05  # dropped, not just loosened


def test_recorded_seeds_replay_exactly(executor, grasps):
    pairs = ordered_pairs(16, [[0, 5], [3, 9]])
    traj = {"joint": np.linspace(grasps[schema.POSTURE][pairs[:, 0]].double().numpy(),
                                 grasps[schema.POSTURE][pairs[:, 1]].double().numpy(), STEPS, axis=1)}
    a = run_experiment(executor, grasps, pairs, traj, runs=2, seed=7, progress=False)
    b = run_experiment(executor, grasps, pairs[::-1].copy(), {"joint": traj["joint"][::-1].copy()}, runs=2, seed=7,
                       progress=False)
    # Same seeds, same physics, whatever the batch: compare execution by execution.
    for k in range(len(a["pair"])):
        m = (b["start"] == a["start"][k]) & (b["goal"] == a["goal"][k]) & (b["run"] == a["run"][k])
        assert b["start_seed"][m][0] == a["start_seed"][k] and b["noise_seed"][m][0] == a["noise_seed"][k]
        np.testing.assert_array_equal(b["drift"][m], a["drift"][k])
    # Replaying one execution on its own from its recorded seeds reproduces it bit for bit.
    k = int(np.flatnonzero(~a["excluded"])[0])
    settle, outcome = replay(executor, grasps, int(a["start"][k]), traj["joint"][a["pair"][k]],
                             int(a["start_seed"][k]), int(a["noise_seed"][k]))
    assert outcome.drift == a["drift"][k] and outcome.success == a["success"][k]
    c = run_experiment(executor, grasps, pairs[:1], {"joint": traj["joint"][:1]}, runs=2, seed=8, progress=False)
    assert not np.array_equal(c["start_seed"], a["start_seed"][:2])


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    cfg = compose_task_config(tmp_path_factory.mktemp("conf"), "regrasp",
                              ["task.time_limit=0.5", "task.task.protocol.steps_per_waypoint=25"])
    return make_torchrl_env(hydra.utils.instantiate(cfg.task))


def test_task_env_passes_check_env_specs_and_holds_its_start_grasp(env):
    check_env_specs(env)
    task = env.base_env._env.task
    env.set_seed(0)
    hold = torch.as_tensor(task.start_ctrl, dtype=torch.float32)
    td = env.rollout(100, policy=lambda td: td.set("action", hold), break_when_any_done=True)
    assert task.start_held and task.episode_seed is not None
    assert td.shape[0] == 10  # 0.5 s of 25 steps at dt 0.002
    assert td["next", "reward"][-1].item() == 1.0 and not td["next", "terminated"].any()
    low = env.action_spec.space.low
    td = env.rollout(100, policy=lambda td: td.set("action", low.clone()), break_when_any_done=True)
    assert td["next", "reward"][-1].item() == 0.0
