"""Env steps per second of the task-oriented grasping env (TorchRL env, random actions, one thread).

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks/test_tog_bench.py``.
One env step = 8 physics steps of 5 ms (conf/task/tog.yaml), plus the hand action head and the
TorchRL wrapper; ``extra_info`` reports steps/s.
"""

import time
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict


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


def test_throughput_against_raw_physics(benchmark, parts):
    """One run, three rates on the same floating-hand scene (joint action, one thread): raw physics
    (``mujoco.rollout`` of the env's compiled model from its reset state, no Python per step), the
    TorchRL env (random actions, 8 physics steps per env step) and PPO training (8 serial envs,
    collection + updates). ``extra_info`` has the rates and the ratios the chapter-6 issue asks for:
    env physics / raw physics (target >= 0.7) and training frames/s / 280 (target >= 3)."""
    import mujoco
    from mujoco import rollout
    from torchrl.collectors import Collector
    from torchrl.envs import SerialEnv
    from torchrl.modules import GRUModule

    from tensorsyn.rl.policy import ActorCritic
    from tensorsyn.rl.ppo import PPO, train

    targets, _ = parts
    head = JointActionHead(HAND)
    make = partial(make_tog_env, partial(TogTask, robot=ROBOTS["floating"]), hand=HAND,
                   physics=PhysicsOptions(timestep=0.005), hand_action=head, targets=targets, episode_steps=40)
    env = make(seed=0)
    td = env.reset()
    physics = env.base_env.composer_env.physics
    model, data = physics.model.ptr, physics.data.ptr
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    n_phys = 8 * STEPS
    ctrl = np.tile(data.ctrl, (1, n_phys, 1))
    start = time.perf_counter()
    rollout.rollout(model, mujoco.MjData(model), state[None], ctrl)
    raw = n_phys / (time.perf_counter() - start)

    start = time.perf_counter()
    for _ in range(STEPS):
        td["action"] = torch.rand(env.action_spec.shape) * 2 - 1
        td = env.step_and_maybe_reset(td)[1]
    env_steps = STEPS / (time.perf_counter() - start)

    policy = ActorCritic(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1],
                         recurrent=partial(GRUModule, hidden_size=64), mlp=[64, 64], critic_mlp=[64, 64], init_scale=0.6)
    ppo = PPO(policy.actor, policy.critic)

    def make_batch():
        return SerialEnv(8, [partial(make, seed=i) for i in range(8)]).append_transform(policy.primer())

    result = {}

    def run():
        t0 = time.perf_counter()
        frames, _ = train(make_batch, ppo, frames_per_batch=320, iterations=3, collector=partial(Collector, backend="direct"),
                          progress=False)
        result["training"] = frames / (time.perf_counter() - t0)

    benchmark.pedantic(run, rounds=1, iterations=1)
    info = benchmark.extra_info
    info["raw_physics_steps_per_second"] = raw
    info["env_steps_per_second"] = env_steps
    info["env_physics_over_raw"] = 8 * env_steps / raw
    info["training_frames_per_second"] = result["training"]
    info["training_over_280"] = result["training"] / 280
