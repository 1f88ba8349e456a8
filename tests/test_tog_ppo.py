"""PPO wiring: the loop runs a few iterations and learns something; the launcher's dry run builds it all."""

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
from tensorsyn.rl.ppo import PPO, episode_stats, evaluate, summarize, train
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
    out = summarize(evaluate(make_env(), actor, n_episodes=3, episode_steps=5))
    assert out["episodes"] == 3 and 0.0 <= out["lift_rate"] <= 1.0


def test_episode_stats_read_the_ends_of_episodes():
    done = torch.tensor([[False, True, False, True]]).unsqueeze(-1)
    td = TensorDict({"next": {"done": done, "reward": torch.ones(1, 4, 1),
                              "episode_reward": torch.tensor([[[1.0], [2.0], [3.0], [6.0]]]),
                              "lifted": torch.tensor([[[0.0], [1.0], [1.0], [0.0]]]),
                              "success": torch.tensor([[[0.0], [1.0], [0.0], [0.0]]])}}, batch_size=[1, 4])
    stats = episode_stats(td)
    assert stats["episodes"] == 2 and stats["return"] == 4.0 and stats["lift_rate"] == 0.5 and stats["success_rate"] == 0.5


def test_collector_entries_build_torchrl_collectors():
    """Every conf/collector entry is a partial of TorchRL's Collector with a backend it accepts."""
    import inspect
    from typing import get_args, get_type_hints

    allowed = get_args(get_args(get_type_hints(Collector.__init__)["backend"])[0])
    for path in sorted((CONF / "collector").glob("*.yaml")):
        factory = instantiate(OmegaConf.load(path))
        assert factory.func is Collector and factory.keywords["backend"] in allowed, path.name
        inspect.signature(Collector.__init__).bind_partial(None, **factory.keywords)


@pytest.mark.parametrize("overrides", [["action=vae", "action.model.epochs=2"], ["action=joint", "robot=jaco"],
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
