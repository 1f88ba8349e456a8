"""PPO wiring: the loop runs a few iterations and learns something; the launcher's dry run builds it all."""

import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict
from torchrl.envs import SerialEnv

from tasks.tog import make_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl import experiment
from tensorsyn.rl.action_space import JointActionHead
from tensorsyn.rl.policy import build_actor_critic
from tensorsyn.rl.ppo import PPO, collector_kwargs, episode_stats, evaluate, summarize, train
from tensorsyn.rl.targets import grasp_targets
from tests.conftest import CONF

pytestmark = pytest.mark.usefixtures("one_thread")
SMALL = ["demonstrations.n_participants=4", "demonstrations.grasps_per_session=2", "policy.synergy.vae.epochs=2",
         "task.episode_steps=4"]


def test_ppo_loop_runs_and_updates(shadow):
    torch.manual_seed(0)
    grasps, names = generate_demonstrations(("hammer",), n_participants=3, grasps_per_session=2)
    targets, head = grasp_targets(grasps, names), JointActionHead(shadow)
    actor, critic, rnn = build_actor_critic(46, 23, rnn="gru", rnn_hidden=16, mlp=[16], critic_mlp=[16])

    def make_env():
        env = SerialEnv(2, lambda: make_tog_env({"robot": {"kind": "floating"}}, hand=shadow,
                                                physics=PhysicsOptions(timestep=0.005), hand_action=head,
                                                targets=targets, episode_steps=5, seed=0))
        return env.append_transform(rnn.make_tensordict_primer())

    before = [p.detach().clone() for p in actor.parameters()]
    log = []
    ppo = PPO(actor, critic, epochs=2, minibatches=2)
    frames = train(make_env, ppo, frames_per_batch=10, iterations=3, collector={"backend": "direct"},
                   on_iteration=lambda i, f, s: log.append((i, f, s)), progress=False)
    assert frames == 30 and [i for i, _, _ in log] == [0, 1, 2]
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


def test_collector_backends_are_checked():
    from omegaconf import OmegaConf

    assert collector_kwargs("direct", 1, None) == {"backend": "direct"}
    for name in ("process", "ray", "submitit"):
        c = OmegaConf.to_container(OmegaConf.load(CONF / f"collector/{name}.yaml"))
        assert collector_kwargs(c["backend"], c["num_collectors"], c["options"])["backend"] == name
    assert collector_kwargs("submitit", 4, {"slurm_kwargs": {}})["num_collectors"] == 4
    with pytest.raises(ValueError, match="collector.backend='mpi'"):
        collector_kwargs("mpi", 1, None)


@pytest.mark.parametrize("overrides", [["policy.action_space=vae"], ["policy.action_space=joint", "robot=jaco"],
                                       ["scale=paper", "collector=submitit", "policy.action_space=pca", "policy.latent_dim=4"]])
def test_launcher_dry_run(overrides, tmp_path):
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog", overrides=[*SMALL, "dry_run=true", *overrides])
    setup = experiment.setup(cfg, tmp_path)
    report = experiment.dry_run(setup, cfg)
    assert report["collector"]["backend"] == cfg.collector.backend
    assert report["action_dim"] == 3 + {"vae": 2, "pca": cfg.policy.latent_dim, "joint": 20}[cfg.policy.action_space]
    assert all(torch.isfinite(torch.tensor(v)) for v in report["losses"].values())
    if "scale=paper" in overrides:
        assert report["n_envs"] == 2048 and report["iterations"] == 20000 and report["actor_parameters"] > 2_000_000
