"""PPO wiring: the loop runs a few iterations and learns something; the launcher's dry run builds it all."""

import json
from functools import partial

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import SerialEnv
from torchrl.modules import GRUModule

from tasks.arm import FloatingRobot
from tasks.tog import TogTask, make_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead
from tensorsyn.rl.experiment import Evaluation, TogExperiment, Training
from tensorsyn.rl.policy import ActorCritic
from tensorsyn.rl.ppo import PPO, episode_stats, evaluate, ray_collector, summarize, train
from tensorsyn.rl.targets import grasp_targets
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


def test_ppo_loop_runs_and_updates(shadow):
    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    targets, head = grasp_targets(grasps, names), JointActionHead(shadow)
    policy = ActorCritic(46, 23, recurrent=partial(GRUModule, hidden_size=16), mlp=[16], critic_mlp=[16], init_scale=0.6)
    actor, critic = policy.actor, policy.critic

    def make_env():
        env = SerialEnv(2, lambda: make_tog_env(partial(TogTask, robot=FloatingRobot), hand=shadow,
                                                physics=PhysicsOptions(timestep=0.005), hand_action=head,
                                                targets=targets, episode_steps=5, seed=0))
        return env.append_transform(policy.primer())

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


def test_collector_entries_build_torchrl_collectors():
    """Every conf/collector entry is a partial of TorchRL's Collector with a backend it accepts."""
    import inspect
    from typing import get_args, get_type_hints

    allowed = get_args(get_args(get_type_hints(Collector.__init__)["backend"])[0])
    for path in sorted((CONF / "collector").glob("*.yaml")):
        factory = instantiate(OmegaConf.load(path))
        if factory.func is ray_collector:
            inspect.signature(ray_collector).bind_partial(None, None, frames_per_batch=1, total_frames=1, **factory.keywords)
            continue
        assert factory.func is Collector and factory.keywords["backend"] in allowed, path.name
        inspect.signature(Collector.__init__).bind_partial(None, **factory.keywords)


@pytest.mark.slow
def test_ray_collection_trains(shadow):
    """collector=ray: a local Ray cluster with 2 workers feeds PPO for 4 iterations; every batch arrives whole (both
    workers' envs), and on the last batch's returns the trained critic's error is well below the initial one's."""
    pytest.importorskip("ray")
    import ray

    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    targets, head = grasp_targets(grasps, names), JointActionHead(shadow)
    policy = ActorCritic(46, 23, recurrent=partial(GRUModule, hidden_size=16), mlp=[16], critic_mlp=[16], init_scale=0.6)
    env_fn = partial(make_tog_env, partial(TogTask, robot=FloatingRobot), hand=shadow, physics=PhysicsOptions(timestep=0.005),
                     hand_action=head, targets=targets, episode_steps=5, seed=0)

    def make_env():
        return SerialEnv(2, env_fn).append_transform(policy.primer())

    ppo = PPO(policy.actor, policy.critic, epochs=4, minibatches=1, lr=3e-3)
    initial = {k: v.clone() for k, v in policy.critic.state_dict().items()}
    batches, update = [], ppo.update
    ppo.update = lambda data: (batches.append(data.clone()), update(data))[1]
    collector = partial(ray_collector, address=None, num_collectors=2, cpus_per_collector=0.5, memory_per_collector=5e8,
                        sync=True, local_cpus=2)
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


@pytest.mark.parametrize("overrides", [["action=vae", "action.model.epochs=2"], ["action=joint", "robot=jaco", "env=composer"],
                                       ["scale=paper", "collector=submitit", "action=pca", "action.model.latent_dim=4"]])
def test_launcher_dry_run(overrides, tmp_path):
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=[*SMALL, "dry_run=true", *overrides])
    report = experiment_from(cfg).setup(tmp_path).dry_run()
    space = overrides[0].split("=")[1] if overrides[0].startswith("action=") else overrides[2].split("=")[1]
    assert report["action_space"] == space and report["robot"] == ("jaco" if "robot=jaco" in overrides else "floating")
    assert report["action_dim"] == 3 + {"vae": 2, "pca": 4, "joint": 20}[space]
    assert all(torch.isfinite(torch.tensor(v)) for v in report["losses"].values())
    if "scale=paper" in overrides:
        assert report["n_envs"] == 2048 and report["iterations"] == 20000 and report["actor_parameters"] > 2_000_000


def test_run_keeps_the_best_checkpoint_and_resumes(tmp_path):
    """Periodic evaluations keep the best checkpoint, the tables' policy; a resumed run continues the
    iteration count from checkpoint_last.pt instead of starting over and keeps its random baseline;
    a time cap records what it did."""
    from tensorsyn.logging import build_logger

    small = [*SMALL, "action=joint", "train.n_envs=2", "train.iterations=4", "train.eval_every=2", "train.checkpoint_every=2",
             "eval.episodes=6", "eval.periodic_episodes=2", "eval.n_envs=2", "eval.random_baseline=true"]
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=small)
    exp = experiment_from(cfg).setup(tmp_path)
    m = exp.run(tmp_path, build_logger(cfg.logger, tmp_path, "tog"))
    assert m["iterations"] == 4 and m["frames"] == 4 * 2 * 4 and not m["time_capped"]
    assert m["best_iteration"] in (2, 4) and (tmp_path / "checkpoint_best.pt").is_file()
    assert m["trained"]["episodes"] == 6 and m["last"]["episodes"] == 6 and "oriented_use" in m["trained"]
    stored = json.loads((tmp_path / "random_baseline.json").read_text())
    assert stored == json.loads(json.dumps(m["random"])) and stored["episodes"] == 6
    (tmp_path / "random_baseline.json").write_text(json.dumps({**stored, "success_rate": 0.123}))
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=[*small, "train.iterations=6", "train.resume=true"])
    m = experiment_from(cfg).setup(tmp_path).run(tmp_path, build_logger(cfg.logger, tmp_path, "tog"))
    assert m["iterations"] == 6 and m["frames"] == 6 * 2 * 4
    assert m["random"]["success_rate"] == 0.123  # the resumed run reuses its random baseline, not a new one
    curve = (tmp_path / "curve.csv").read_text().splitlines()
    assert [int(float(r.split(",")[0])) for r in curve[1:]] == list(range(6))
