"""Env steps per second of the task-oriented grasping env (TorchRL env, random actions, one thread).

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks/test_tog_bench.py``.
One env step = 8 physics steps of 5 ms (conf/task/tog.yaml), plus the hand action head and the
TorchRL wrapper; ``extra_info`` reports steps/s.
"""

import time
from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from functools import partial

from tasks.tog import TogTask, make_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead, SynergyActionHead
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.synergy import VAE

CONF = Path(__file__).resolve().parents[2] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))
ROBOTS = {name: instantiate(OmegaConf.load(CONF / f"robot/{name}.yaml")) for name in ("floating", "jaco")}
STEPS = 100

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def parts():
    grasps, names = generate_demonstrations(("hammer", "flashlight", "bulb"), n_participants=10, grasps_per_session=2)
    retarget = instantiate(OmegaConf.load(CONF / "retarget/shadow.yaml"), _partial_=True)(hand=HAND)
    postures = TensorDict({"posture": retarget(grasps["keypoints"])}, batch_size=[grasps.batch_size[0]])
    vae = SynergyActionHead(HAND, partial(VAE, latent_dim=2, epochs=2)).fit(postures, seed=0)
    return grasp_targets(grasps, names), vae


@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("space", ["joint", "vae"])
def test_env_steps_per_second(benchmark, parts, robot, space):
    targets, vae = parts
    head = vae if space == "vae" else JointActionHead(HAND)
    env = make_tog_env(partial(TogTask, robot=ROBOTS[robot]), hand=HAND, physics=PhysicsOptions(timestep=0.005),
                       hand_action=head, targets=targets, episode_steps=40, seed=0)
    env.set_seed(0)
    td = env.reset()

    cpu = []

    def run():
        nonlocal td
        start = time.process_time()
        for _ in range(STEPS):
            td["action"] = torch.rand(env.action_spec.shape) * 2 - 1
            td = env.step_and_maybe_reset(td)[1]
        cpu.append(time.process_time() - start)

    benchmark.pedantic(run, rounds=3, iterations=1, warmup_rounds=1)
    benchmark.extra_info["env_steps_per_second"] = STEPS / benchmark.stats.stats.mean
    # CPU time does not count the time other processes on a shared machine take: the env's own cost
    benchmark.extra_info["env_steps_per_cpu_second"] = STEPS / (sum(cpu[1:]) / len(cpu[1:]))
    benchmark.extra_info["physics_steps_per_env_step"] = 8
