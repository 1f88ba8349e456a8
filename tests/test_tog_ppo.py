"""PPO wiring: the loop runs a few iterations and learns something; the launcher's dry run builds it all."""

import json
import math
from functools import partial

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import ExplorationType, SerialEnv, set_exploration_type
from torchrl.modules import GRUModule

from tasks.arm import FloatingRobot
from tasks.tog import TogTask, make_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead
from tensorsyn.rl.experiment import Evaluation, TogExperiment, Training
from tensorsyn.rl.policy import ActorCritic
from tensorsyn.rl.collectors import WorkerDied, process_collector, ray_collector
from tensorsyn.rl.ppo import PPO, EntropyCollapse, episode_stats, evaluate, summarize, train
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.runs import json_text
from tests.conftest import CONF

pytestmark = pytest.mark.usefixtures("one_thread")
SMALL = ["grasps.demonstrations.n_participants=4", "grasps.demonstrations.grasps_per_session=2", "task.episode_steps=4"]


def experiment_from(cfg) -> TogExperiment:
    """What launchers/tog.py builds from a composed config."""
    return TogExperiment(hand=instantiate(cfg.hand), physics=instantiate(cfg.physics), env=instantiate(cfg.task),
                         action=instantiate(cfg.action), policy=instantiate(cfg.policy), ppo=instantiate(cfg.ppo),
                         collector=instantiate(cfg.collector), retarget=instantiate(cfg.retarget, _partial_=True),
                         grasps=instantiate(cfg.grasps), tools=list(cfg.task.task.tools), episode_steps=cfg.task.episode_steps,
                         train=Training(**cfg.train), eval=Evaluation(**cfg.eval), seed=cfg.seed, progress=False)


def _dims(env_fn) -> tuple[int, int]:
    """(observation, action) widths from the env's specs (the action's grows with the palm and the head)."""
    env = env_fn()
    dims = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    env.close()
    return dims


def test_ppo_loop_runs_and_updates(shadow):
    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    targets, head = grasp_targets(grasps, names), JointActionHead(shadow)
    env_fn = partial(make_tog_env, partial(TogTask, robot=FloatingRobot), hand=shadow, physics=PhysicsOptions(timestep=0.005),
                     hand_action=head, targets=targets, episode_steps=5, seed=0, tools=["hammer"])
    policy = ActorCritic(*_dims(env_fn), recurrent=partial(GRUModule, hidden_size=16), mlp=[16], critic_mlp=[16], init_scale=0.6)
    actor, critic = policy.actor, policy.critic

    def make_env():
        return SerialEnv(2, env_fn).append_transform(policy.primer())

    before = [p.detach().clone() for p in actor.parameters()]
    log = []
    ppo = PPO(actor, critic, epochs=2, minibatches=2)
    frames, done = train(make_env, ppo, frames_per_batch=10, iterations=3, collector=partial(Collector, backend="direct"),
                         on_iteration=lambda i, f, s: log.append((i, f, s)), progress=False)
    assert frames == 30 and done == 3 and [i for i, _, _ in log] == [0, 1, 2]
    assert all(s["episodes"] == 2 for _, _, s in log)          # each env ends one 5-step episode per batch
    assert all(torch.isfinite(torch.tensor([s["loss_objective"], s["loss_critic"], s["return"]])).all() for *_, s in log)
    assert any(not torch.equal(a, b) for a, b in zip(before, actor.parameters()))
    out = summarize(evaluate(make_env(), actor, n_episodes=3, episode_steps=5), ("use", "handoff"), ("hammer",))
    assert out["episodes"] == 3 and 0.0 <= out["success_rate"] <= 1.0 and list(out["by_category"]) == ["hammer"]
    assert all({"entropy", "kl_approx", "clip_fraction"} <= set(s) for *_, s in log)
    with pytest.raises(EntropyCollapse) as err:  # the guard stops train() and says where
        train(make_env, PPO(actor, critic, epochs=1, min_entropy=100.0), frames_per_batch=10, iterations=2,
              collector=partial(Collector, backend="direct"), progress=False)
    assert "at iteration 0 (10 frames)" in " ".join(err.value.__notes__)


def test_episode_stats_read_the_ends_of_episodes():
    done = torch.tensor([[False, True, False, True]]).unsqueeze(-1)
    td = TensorDict({"next": {"done": done, "reward": torch.ones(1, 4, 1),
                              "episode_reward": torch.tensor([[[1.0], [2.0], [3.0], [6.0]]]),
                              "success": torch.tensor([[[0.0], [1.0], [1.0], [0.0]]]),
                              "oriented": torch.tensor([[[1.0], [0.0], [1.0], [1.0]]]),
                              "diverged": torch.tensor([[[0.0], [0.0], [0.0], [1.0]]])}}, batch_size=[1, 4])
    stats = episode_stats(td)
    assert stats["episodes"] == 2 and stats["return"] == 4.0 and stats["success_rate"] == 0.5
    assert stats["oriented_share"] == 0.0  # the one success (step 1) grasped nearer the other target
    assert stats["diverging_steps"] == 1.0


def test_summary_counts_orientation_among_successes_per_intent_and_category():
    import numpy as np

    from tensorsyn.rl.ppo import wilson_interval

    outcome = {"return": np.ones(6), "success": np.array([1, 1, 1, 0, 1, 0.0]), "oriented": np.array([1, 0, 1, 1, 1, 1.0]),
               "intent": np.array([0, 0, 1, 1, 1, 0]), "category": np.array([0, 0, 0, 0, 2, 2]),
               "target_distances": np.zeros((6, 2))}
    s = summarize(outcome, ("use", "handoff"), ("hammer", "flashlight", "bulb"))
    assert s["success_rate"] == 4 / 6 and s["oriented_share"] == 3 / 4
    assert s["oriented_use"] == 0.5 and s["oriented_handoff"] == 1.0 and s["successes_use"] == 2
    assert s["by_category"]["hammer"] == {"episodes": 4, "success_rate": 0.75, "oriented_use": 0.5, "oriented_handoff": 1.0}
    assert np.isnan(s["by_category"]["bulb"]["oriented_use"])  # its one use episode failed: no share to report
    lo, hi = wilson_interval(0, 1000)
    assert lo == 0.0 and 0.002 < hi < 0.005 and s["success_ci95"][0] < 4 / 6 < s["success_ci95"][1]


def _rollout(policy, obs_dim: int = 6, n: int = 4, steps: int = 5, seed: int = 0) -> TensorDict:
    """A [n, steps] batch with the actor's sampled actions and log-probabilities, as a collector stores it."""
    g = torch.Generator().manual_seed(seed)
    td = TensorDict({"observation": torch.randn(n, steps, obs_dim, generator=g),
                     "next": {"observation": torch.randn(n, steps, obs_dim, generator=g),
                              "reward": torch.randn(n, steps, 1, generator=g),
                              "done": torch.zeros(n, steps, 1, dtype=torch.bool),
                              "terminated": torch.zeros(n, steps, 1, dtype=torch.bool)}}, [n, steps])
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        policy.actor(td)
    return td


def _output_layer(policy) -> torch.nn.Linear:
    """The actor's last linear layer: outputs [loc (act_dim), pre-scale (act_dim)]."""
    return [m for m in policy.actor.modules() if isinstance(m, torch.nn.Linear)][-1]


def test_policy_std_cannot_fall_below_min_scale():
    """The bound makes a collapsed Gaussian impossible: however far the head drives the scale down, the
    std is policy.min_scale and the Gaussian's entropy at least its value there (TorchRL's default
    mapping would reach 0.01); the initial std is policy.init_scale."""
    policy = ActorCritic(6, 3, recurrent=None, mlp=[16], critic_mlp=[16], init_scale=0.6, min_scale=0.1)
    out = _output_layer(policy)
    with torch.no_grad():
        out.weight.zero_()
        out.bias.zero_()
        assert torch.allclose(_rollout(policy)["scale"], torch.tensor(0.6))
        out.bias[3:] = -1e4
    td = _rollout(policy)
    assert torch.equal(td["scale"], torch.full_like(td["scale"], 0.1))
    gaussian = torch.distributions.Normal(td["loc"], td["scale"]).entropy().sum(-1)
    assert torch.allclose(gaussian, torch.tensor(3 * (0.5 * math.log(2 * math.pi * math.e) + math.log(0.1))))
    with pytest.raises(ValueError, match="policy.min_scale"):
        ActorCritic(6, 3, recurrent=None, mlp=[16], critic_mlp=[16], init_scale=0.6, min_scale=0.6)


def test_entropy_term_enters_the_loss_and_raises_the_entropy():
    """loss_entropy = -entropy_coeff * entropy is in the minimised total: a gradient step on it alone
    raises the policy's entropy (same noise before and after); update() logs entropy, KL, clip fraction."""
    torch.manual_seed(0)
    policy = ActorCritic(6, 3, recurrent=None, mlp=[16], critic_mlp=[16], init_scale=0.6)
    ppo = PPO(policy.actor, policy.critic, entropy_coeff=0.5, epochs=1, minibatches=1)
    data = _rollout(policy)
    ppo.advantage(data)

    def terms():
        torch.manual_seed(1)  # the Monte-Carlo entropy estimate's sample
        return ppo.loss(data.clone())

    before = terms()
    torch.testing.assert_close(before["loss_entropy"], -0.5 * before["entropy"])
    ppo.optim.zero_grad()
    before["loss_entropy"].backward()
    with torch.no_grad():
        for p in policy.actor.parameters():
            p -= 0.05 * p.grad
    assert terms()["entropy"] > before["entropy"] + 1e-3
    stats = PPO(policy.actor, policy.critic, epochs=2, minibatches=2).update(_rollout(policy))
    assert {"entropy", "entropy_per_dim", "kl_approx", "clip_fraction", "loss_entropy"} <= set(stats)
    assert 0.0 <= stats["clip_fraction"] <= 1.0 and math.isfinite(stats["kl_approx"])
    assert stats["entropy_per_dim"] == pytest.approx(stats["entropy"] / 3)
    with pytest.raises(ValueError, match="ppo.entropy_coeff"):
        PPO(policy.actor, policy.critic, entropy_coeff=-1e-3)


def test_a_collapsed_policy_stops_the_run():
    """What the std floor cannot prevent (means deep in the tanh's saturation) the guard catches: the
    update raises EntropyCollapse naming ppo.min_entropy instead of training on; unsaturated, it trains."""
    policy = ActorCritic(6, 3, recurrent=None, mlp=[16], critic_mlp=[16], init_scale=0.6)
    PPO(policy.actor, policy.critic, epochs=1).update(_rollout(policy))  # the default bound: a fresh policy trains
    with torch.no_grad():
        _output_layer(policy).bias[:3] = 40.0
    with pytest.raises(EntropyCollapse, match=r"ppo.min_entropy=-3.0"):
        PPO(policy.actor, policy.critic, epochs=1).update(_rollout(policy))


def test_collector_entries_build_torchrl_collectors():
    """Every conf/collector entry is a partial of TorchRL's Collector with a backend it accepts, or of
    one of tensorsyn.rl.collectors' factories with arguments it takes."""
    import inspect
    from typing import get_args, get_type_hints

    allowed = get_args(get_args(get_type_hints(Collector.__init__)["backend"])[0])
    for path in sorted((CONF / "collector").glob("*.yaml")):
        factory = instantiate(OmegaConf.load(path))
        if factory.func in (ray_collector, process_collector):
            inspect.signature(factory.func).bind(None, None, frames_per_batch=1, total_frames=1, **factory.keywords)
            continue
        assert factory.func is Collector and factory.keywords["backend"] in allowed, path.name
        inspect.signature(Collector.__init__).bind_partial(None, **factory.keywords)
    with pytest.raises(ValueError, match="collector.num_collectors=0"):
        process_collector(None, None, frames_per_batch=1, total_frames=1, num_collectors=0)


@pytest.mark.slow
def test_process_collection_trains_on_every_core(shadow):
    """collector=process: one worker process per core, each stepping its own batched env; every batch is
    one worker's whole [n_envs, T] rollout, the actor trains, and the learner's torch thread count is
    what it was before (TorchRL's shutdown raises it; more threads made PPO updates 10-40x slower here)."""
    from tasks.tog_batched import make_batched_tog_env
    from tensorsyn.rl.collectors import cores

    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    env_fn = partial(make_batched_tog_env, partial(TogTask, robot=FloatingRobot), hand=shadow,
                     physics=PhysicsOptions(timestep=0.005), hand_action=JointActionHead(shadow),
                     targets=grasp_targets(grasps, names), episode_steps=5, n_envs=2, seed=0, tools=["hammer"])
    policy = ActorCritic(*_dims(env_fn), recurrent=partial(GRUModule, hidden_size=16), mlp=[16], critic_mlp=[16], init_scale=0.6)

    def make_env():  # nested: the spawned workers get it by value
        return env_fn().append_transform(policy.primer())

    ppo = PPO(policy.actor, policy.critic, epochs=2, minibatches=1)
    batches, update = [], ppo.update
    ppo.update = lambda data: (batches.append(data.batch_size), update(data))[1]
    before = [p.detach().clone() for p in policy.actor.parameters()]
    threads = torch.get_num_threads()
    frames, done = train(make_env, ppo, frames_per_batch=10, iterations=2 * cores(), progress=False,
                         collector=partial(process_collector, num_collectors=None))
    assert done == 2 * cores() and frames == 20 * cores() and batches == [torch.Size([2, 5])] * done
    assert any(not torch.equal(a, b) for a, b in zip(before, policy.actor.parameters()))
    assert torch.get_num_threads() == threads


def _ray_parts(shadow):
    """A small policy and an env factory of 2 composer envs (5-step episodes) for each Ray worker."""
    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    targets, head = grasp_targets(grasps, names), JointActionHead(shadow)
    env_fn = partial(make_tog_env, partial(TogTask, robot=FloatingRobot), hand=shadow, physics=PhysicsOptions(timestep=0.005),
                     hand_action=head, targets=targets, episode_steps=5, seed=0, tools=["hammer"])
    policy = ActorCritic(*_dims(env_fn), recurrent=partial(GRUModule, hidden_size=16), mlp=[16], critic_mlp=[16], init_scale=0.6)
    # a local cluster on this machine's 2 cores; no fixed timeout anywhere in its weight sync
    collector = partial(ray_collector, address=None, num_collectors=2, cpus_per_collector=0.5, memory_per_collector=5e8,
                        sync=True, local_cpus=2)

    def make_env():  # nested: Ray pickles it by value (the workers cannot import this test module)
        return SerialEnv(2, env_fn).append_transform(policy.primer())

    return policy, make_env, collector


@pytest.mark.slow
def test_ray_collection_trains(shadow):
    """collector=ray: a local Ray cluster with 2 workers feeds PPO for 4 iterations; every batch arrives whole (both
    workers' envs), and on the last batch's returns the trained critic's error is well below the initial one's."""
    pytest.importorskip("ray")
    import ray

    policy, make_env, collector = _ray_parts(shadow)
    ppo = PPO(policy.actor, policy.critic, epochs=4, minibatches=1, lr=3e-3)
    initial = {k: v.clone() for k, v in policy.critic.state_dict().items()}
    batches, update = [], ppo.update
    ppo.update = lambda data: (batches.append(data.clone()), update(data))[1]
    try:
        frames, done = train(make_env, ppo, frames_per_batch=20, iterations=4, collector=collector, progress=False)
    finally:
        ray.shutdown()
    assert done == 4 and frames == 80
    trained = {k: v.clone() for k, v in policy.critic.state_dict().items()}
    assert all(b.batch_size == torch.Size([4, 5]) for b in batches)  # 2 workers x 2 envs, 5 steps each
    first = batches[-1]  # whole 5-step episodes: the discounted return-to-go is the critic's exact target
    reward = first["next", "reward"].squeeze(-1)
    target = torch.zeros_like(reward)
    running = torch.zeros(reward.shape[0])
    for t in reversed(range(reward.shape[1])):
        running = reward[:, t] + 0.99 * running
        target[:, t] = running

    def critic_error(state):
        policy.critic.load_state_dict(state)
        with torch.no_grad():
            return float(((policy.critic(first.clone())["state_value"].squeeze(-1) - target) ** 2).mean())

    assert critic_error(trained) < 0.75 * critic_error(initial)


@pytest.mark.slow
def test_ray_weights_reach_every_worker_and_a_dead_worker_is_named(shadow):
    """The learner's weights reach both workers before their next rollout (zeroed weights: every action
    location of the next batch is 0); a worker killed mid-run stops the iteration with WorkerDied
    naming it (index, pid), not with a store timeout."""
    pytest.importorskip("ray")
    import os
    import signal

    import ray

    policy, make_env, collector = _ray_parts(shadow)
    coll = collector(make_env, policy.actor, frames_per_batch=20, total_frames=200)
    try:
        batches = iter(coll)
        assert next(batches)["loc"].abs().sum() > 0
        with torch.no_grad():
            for p in policy.actor.parameters():
                p.zero_()
        coll.update_policy_weights_()
        after = next(batches)
        assert after.batch_size[:2] == torch.Size([2, 2]) and torch.equal(after["loc"], torch.zeros_like(after["loc"]))
        pid, node = coll.worker_processes[1]
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(WorkerDied, match=rf"worker 1 of 2 \(actor [0-9a-f]+, pid {pid}, node {node}\) died"):
            next(batches)
    finally:
        coll.shutdown()
        ray.shutdown()


@pytest.mark.parametrize("overrides", [["action=vae", "action.model.epochs=2"], ["action=joint", "robot=jaco", "env=composer"],
                                       ["scale=paper", "collector=submitit", "action=pca", "action.model.latent_dim=4"]])
def test_launcher_dry_run(overrides, tmp_path):
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=[*SMALL, "dry_run=true", *overrides])
    exp = experiment_from(cfg).setup(tmp_path)
    report = exp.dry_run()
    space = overrides[0].split("=")[1] if overrides[0].startswith("action=") else overrides[2].split("=")[1]
    assert report["action_space"] == space and report["robot"] == ("jaco" if "robot=jaco" in overrides else "floating")
    palm = 6 if cfg.task.task.rotation else 3
    assert report["action_dim"] == palm + {"vae": 2, "pca": 4}.get(space, exp.head.dim)
    assert all(torch.isfinite(torch.tensor(v)) for v in report["losses"].values())
    if "scale=paper" in overrides:
        assert report["n_envs"] == 2048 and report["iterations"] == 20000 and report["actor_parameters"] > 2_000_000


def test_run_keeps_the_best_checkpoint_and_resumes(tmp_path):
    """Periodic evaluations keep the best checkpoint, the tables' policy; a resumed run continues the
    iteration count from checkpoint_last.pt instead of starting over and keeps its random baseline;
    a time cap records what it did."""
    from tensorsyn.logging import build_logger

    small = [*SMALL, "action=joint", "collector=direct", "train.n_envs=2", "train.iterations=4", "train.eval_every=2", "train.checkpoint_every=2",
             "eval.episodes=6", "eval.periodic_episodes=2", "eval.n_envs=2", "eval.random_baseline=true"]
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=small)
    exp = experiment_from(cfg).setup(tmp_path)
    m = exp.run(tmp_path, build_logger(cfg.logger, tmp_path, "tog"))
    assert m["iterations"] == 4 and m["frames"] == 4 * 2 * 4 and not m["time_capped"]
    assert m["best_iteration"] in (2, 4) and (tmp_path / "checkpoint_best.pt").is_file()
    assert m["trained"]["episodes"] == 6 and m["last"]["episodes"] == 6 and "oriented_use" in m["trained"]
    stored = json.loads((tmp_path / "random_baseline.json").read_text())
    assert stored == json.loads(json_text(m["random"])) and stored["episodes"] == 6  # NaN stored as null
    (tmp_path / "random_baseline.json").write_text(json.dumps({**stored, "success_rate": 0.123}))
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=[*small, "train.iterations=6", "train.resume=true"])
    m = experiment_from(cfg).setup(tmp_path).run(tmp_path, build_logger(cfg.logger, tmp_path, "tog"))
    assert m["iterations"] == 6 and m["frames"] == 6 * 2 * 4
    assert m["random"]["success_rate"] == 0.123  # the resumed run reuses its random baseline, not a new one
    curve = (tmp_path / "curve.csv").read_text().splitlines()
    assert [int(float(r.split(",")[0])) for r in curve[1:]] == list(range(6))
