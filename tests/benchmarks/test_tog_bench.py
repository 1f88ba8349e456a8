"""Env steps per second of the task-oriented grasping env (TorchRL env, random actions, one thread), and
the batched env and training against raw physics.

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks/test_tog_bench.py``.
One env step = 8 physics steps of 5 ms (conf/tog.yaml task.task), plus the hand action head and the
TorchRL wrapper; ``extra_info`` reports steps/s.
"""

import os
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


def _timed(fn):
    """(wall seconds, CPU seconds of this process) of ``fn()``: CPU time leaves out what other
    processes on a shared machine take."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def _random_steps(env, n):
    td = env.reset()
    for _ in range(n):
        td["action"] = torch.rand(env.action_spec.shape) * 2 - 1
        td = env.step_and_maybe_reset(td)[1]


def _recorded_physics(env, warmup: int, n: int):
    """``warmup`` then ``n`` random steps of a batched env (env=batched), recording what its physics
    stepped from in the ``n``: (model, every world's full physics state at every step [N, nstate], its
    controls for the step's 8 physics steps [N, 8, nu]), for :func:`_replay`."""
    import mujoco

    base = env.base_env
    model, full, advance = base._model, mujoco.mjtState.mjSTATE_FULLPHYSICS, base._advance
    states, controls = [], []

    def recording(worlds):
        for i in worlds:
            state = np.empty(mujoco.mj_stateSize(model, full))
            mujoco.mj_getState(model, base._datas[i], state, full)
            states.append(state)
            controls.append(base._datas[i].ctrl.copy())
        advance(worlds)

    base._advance = recording
    _random_steps(env, warmup)
    states.clear()
    controls.clear()
    _random_steps(env, n)
    base._advance = advance
    return model, np.stack(states), np.repeat(np.stack(controls)[:, None], 8, axis=1)


def _replay(model, init, ctrl, nthread: int):
    """Raw physics of the recorded steps: ``mujoco.rollout`` on ``nthread`` threads, no Python per step."""
    import mujoco
    from mujoco import rollout

    rollout.rollout(model, [mujoco.MjData(model) for _ in range(nthread)], init, ctrl)


def test_throughput_against_raw_physics(benchmark, parts):
    """One run, on the same floating-hand scene (joint action, one thread), wall and CPU time: the
    batched env (env=batched, ``train.n_envs`` worlds, random actions, 8 physics steps per env step),
    raw physics of the same work (``mujoco.rollout`` of the compiled model from every state the batched
    env stepped from, under the controls it applied: no Python per step), the composer env
    (env=composer, one env), and PPO training with each, in steady state (after the first iteration;
    the composer baseline: 8 serial envs, 8 epochs of 2 minibatches; the batched env: conf/tog.yaml's
    ``train.n_envs`` and ``ppo``). ``extra_info`` has the rates and the ratios the chapter-6
    issue asks for: env physics / raw physics (target >= 0.7), training frames/s / 280 (target >= 3)
    and, measured in this run, batched / composer training (the 280 frames/s came from an idle machine).
    Also on every core (wall time): the batched env stepping its worlds on one thread per core
    (``nthread``) and raw physics on ``mujoco.rollout``'s threads, each over its one-thread rate: the
    most a one-process threaded env could give, against what the physics alone gives."""
    from torchrl.collectors import Collector

    from tasks.tog import make_tog_envs
    from tasks.tog_batched import make_batched_tog_env
    from tensorsyn.rl.collectors import cores
    from tensorsyn.rl.ppo import train

    targets, _ = parts
    kw = dict(hand=HAND, physics=PhysicsOptions(timestep=0.005), hand_action=JointActionHead(HAND), targets=targets,
              episode_steps=40)
    task = partial(TogTask, robot=ROBOTS["floating"])
    cfg = OmegaConf.load(CONF / "tog.yaml")
    n_worlds, steps = int(cfg.train.n_envs), STEPS // 2
    info = benchmark.extra_info

    # the batched env, recording what it stepped from; recording costs a copy of each state: the same
    # steps are timed again without it
    batched_env = make_batched_tog_env(task, n_envs=n_worlds, seed=0, **kw)
    model, init, ctrl = _recorded_physics(batched_env, 3, steps)
    batched = _timed(lambda: _random_steps(batched_env, steps))
    batched_env.close()
    raw = _timed(lambda: _replay(model, init, ctrl, 1))
    n_phys = 8 * len(init)
    # the same on every core: the batched env's worlds on a thread pool (env=batched nthread), raw physics
    # on mujoco.rollout's threads; wall time (CPU time sums the threads)
    n_cores = cores()
    threaded_env = make_batched_tog_env(task, n_envs=n_worlds, seed=0, nthread=n_cores, **kw)
    _random_steps(threaded_env, 3)
    threaded = _timed(lambda: _random_steps(threaded_env, steps))
    threaded_env.close()
    raw_threads = _timed(lambda: _replay(model, init, ctrl, n_cores))
    info["cores"] = n_cores
    info["batched_env_all_threads_steps_per_second"] = n_worlds * steps / threaded[0]
    info["batched_env_all_threads_over_one_thread"] = batched[0] / threaded[0]
    info["raw_physics_all_threads_steps_per_second"] = n_phys / raw_threads[0]
    info["raw_physics_all_threads_over_one_thread"] = raw[0] / raw_threads[0]
    env = make_tog_env(task, seed=0, **kw)
    composer = _timed(lambda: _random_steps(env, STEPS))
    env.close()
    for clock, i in (("", 0), ("_cpu", 1)):
        info[f"raw_physics_steps_per_second{clock}"] = n_phys / raw[i]
        info[f"composer_env_steps_per_second{clock}"] = STEPS / composer[i]
        info[f"batched_env_steps_per_second{clock}"] = n_worlds * steps / batched[i]
        info[f"composer_env_physics_over_raw{clock}"] = 8 * STEPS / composer[i] / (n_phys / raw[i])
        info[f"env_physics_over_raw{clock}"] = 8 * n_worlds * steps / batched[i] / (n_phys / raw[i])

    def training(factory, n_envs, ppo_cfg, iterations):
        probe = factory(task, n_envs=1, seed=0, **kw)
        policy = instantiate(OmegaConf.load(CONF / "tog.yaml").policy)(probe.observation_spec["observation"].shape[-1],
                                                                             probe.action_spec.shape[-1])
        ppo = instantiate(ppo_cfg)(policy.actor, policy.critic)
        marks = []

        def mark(i, frames, stats):
            marks.append((frames, time.perf_counter(), time.process_time()))

        train(lambda: factory(task, n_envs=n_envs, seed=0, **kw).append_transform(policy.primer()), ppo,
              frames_per_batch=n_envs * 40, iterations=iterations, collector=partial(Collector, backend="direct"),
              progress=False, on_iteration=mark)
        (f0, w0, c0), (f1, w1, c1) = marks[0], marks[-1]
        return (f1 - f0) / (w1 - w0), (f1 - f0) / (c1 - c0)

    baseline_ppo = OmegaConf.merge(OmegaConf.load(CONF / "tog.yaml").ppo, {"epochs": 8, "minibatches": 2})
    result = {}

    def run():
        result["composer"] = training(make_tog_envs, 8, baseline_ppo, 4)
        result["batched"] = training(make_batched_tog_env, n_worlds, OmegaConf.load(CONF / "tog.yaml").ppo, 3)

    benchmark.pedantic(run, rounds=1, iterations=1)
    for clock, i in (("", 0), ("_cpu", 1)):
        info[f"composer_training_frames_per_second{clock}"] = result["composer"][i]
        info[f"training_frames_per_second{clock}"] = result["batched"][i]
        info[f"training_over_280{clock}"] = result["batched"][i] / 280
        info[f"training_batched_over_composer{clock}"] = result["batched"][i] / result["composer"][i]
    info["load_average_1min"] = os.getloadavg()[0]


def _children_cpu_seconds() -> float:
    """CPU seconds (user + system) of this process's live child processes (the collector workers)."""
    tick, me, total = os.sysconf("SC_CLK_TCK"), os.getpid(), 0.0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == me:  # fields[1]: the parent pid
            total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
    return total


def test_training_on_all_cores(benchmark, parts):
    """One run, the shipped training (env=batched with conf/tog.yaml's train.n_envs worlds, the palm action
    conf/tog.yaml task.task ships, joint head, its ``policy`` and ``ppo``): frames/s in steady state (after the
    first batch, so worker start-up is left out) on one core (collector=direct: collect, then update, in
    one process), with collector=process on one worker (its collection overlaps the learner's update),
    and on every core (collector=process, one worker per core). The one-core rate is measured before and
    after the others (the machine's load drifts) and their mean is the baseline. ``extra_info``: wall
    frames/s, CPU ms per frame (learner + workers) and the ratio the chapter-6 issue asks for,
    ``all_cores_over_one_core`` (goal >= 1.7 on 2 cores). On a shared machine the wall ratio is what the
    other processes left; ``cpu_bound_speedup`` = cores x one core's CPU per frame / all cores' CPU per
    frame is the rate the cores would give if they were ours, and ``update_share`` (the learner's update
    CPU per batch over the batch's whole CPU) says whether the update bounds it (above 1 / cores).
    ``raw_physics_all_cores_over_one_core`` (``mujoco.rollout`` of the env's own recorded steps on every
    core over one core, wall, the mean of before and after) is what the machine gave any design at that
    time: the ceiling to read ``all_cores_over_one_core`` against (a busy or shared core lowers both)."""
    from hydra import compose, initialize_config_dir
    from torchrl.collectors import Collector

    from tensorsyn.rl.collectors import cores, process_collector
    from tensorsyn.rl.ppo import train

    targets, _ = parts
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog")
    n_worlds, steps = int(cfg.train.n_envs), int(cfg.task.episode_steps)
    make_env = partial(instantiate(cfg.task), hand=HAND, physics=instantiate(cfg.physics), hand_action=JointActionHead(HAND),
                       targets=targets, episode_steps=steps, n_envs=n_worlds, seed=0)
    probe = make_env(n_envs=1)
    dims = probe.observation_spec["observation"].shape[-1], probe.action_spec.shape[-1]
    probe.close()
    n_cores, info = cores(), benchmark.extra_info

    def physics_ceiling():
        env = make_env()
        model, init, ctrl = _recorded_physics(env, 3, 20)
        env.close()
        return _timed(lambda: _replay(model, init, ctrl, 1))[0] / _timed(lambda: _replay(model, init, ctrl, n_cores))[0]

    def training(collector, iterations):
        policy = instantiate(OmegaConf.load(CONF / "tog.yaml").policy)(*dims)
        ppo = instantiate(OmegaConf.load(CONF / "tog.yaml").ppo)(policy.actor, policy.critic)
        update, update_cpu = ppo.update, []

        def timed_update(data):
            start = time.process_time()
            out = update(data)
            update_cpu.append(time.process_time() - start)
            return out

        ppo.update = timed_update
        marks = []
        train(lambda: make_env().append_transform(policy.primer()), ppo, frames_per_batch=n_worlds * steps,
              iterations=iterations, collector=collector, progress=False,
              on_iteration=lambda i, f, s: marks.append((f, time.perf_counter(), time.process_time(), _children_cpu_seconds())))
        (f0, w0, l0, c0), (f1, w1, l1, c1) = marks[0], marks[-1]
        learner, workers = (l1 - l0) / (f1 - f0), (c1 - c0) / (f1 - f0)
        return {"fps": (f1 - f0) / (w1 - w0), "cpu_per_frame": learner + workers, "learner_cpu_per_frame": learner,
                "workers_cpu_per_frame": workers,
                "update_share": sum(update_cpu[1:]) / len(update_cpu[1:]) / ((learner + workers) * n_worlds * steps)}

    result = {}

    def run():
        result["ceiling_before"] = physics_ceiling()
        result["one_core_before"] = training(partial(Collector, backend="direct"), 4)
        result["one_worker"] = training(partial(process_collector, num_collectors=1), 4)
        result["all_cores"] = training(partial(process_collector, num_collectors=None), 4 * n_cores)
        result["one_core_after"] = training(partial(Collector, backend="direct"), 4)
        result["one_core"] = {k: (result["one_core_before"][k] + result["one_core_after"][k]) / 2 for k in result["all_cores"]}
        info["raw_physics_all_cores_over_one_core"] = (result.pop("ceiling_before") + physics_ceiling()) / 2

    benchmark.pedantic(run, rounds=1, iterations=1)
    for name, r in result.items():
        info[f"{name}_training_frames_per_second"] = r["fps"]
        info[f"{name}_cpu_ms_per_frame"] = 1e3 * r["cpu_per_frame"]
        info[f"{name}_learner_cpu_ms_per_frame"] = 1e3 * r["learner_cpu_per_frame"]
        info[f"{name}_workers_cpu_ms_per_frame"] = 1e3 * r["workers_cpu_per_frame"]
        info[f"{name}_update_share"] = r["update_share"]
    info["cores"] = n_cores
    info["all_cores_over_one_core"] = result["all_cores"]["fps"] / result["one_core"]["fps"]
    info["all_cores_over_one_worker"] = result["all_cores"]["fps"] / result["one_worker"]["fps"]
    info["cpu_bound_speedup"] = n_cores * result["one_core"]["cpu_per_frame"] / result["all_cores"]["cpu_per_frame"]
    info["load_average_1min"] = os.getloadavg()[0]
    assert result["all_cores"]["update_share"] < 1 / n_cores  # the update does not bound the all-core rate
