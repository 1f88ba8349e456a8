"""One chapter-6 experiment from a composed config: human grasps -> targets + synergy -> env -> PPO.

``setup`` builds everything (demonstrations or ContactPose, retargeting, grasp targets, the
synergy model on the retargeted postures, the action head, env factories, actor and critic);
``run`` evaluates a random policy, trains, evaluates the trained policy (and the unseen variants)
and writes the curves; ``dry_run`` checks the pieces and the collector configuration, and exits.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict

from tensorsyn.data.contactpose import OBJECT_ID, load_contactpose
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.runs import atomic_write
from tensorsyn.rl.action_space import HandActionHead, build_action_head
from tensorsyn.rl.policy import build_actor_critic, count_parameters
from tensorsyn.rl.ppo import PPO, DISTRIBUTED, collector_kwargs, evaluate, summarize, train
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.tools import CATEGORIES, INTENTS, tool, variants


@dataclass
class Setup:
    hand: object
    head: HandActionHead
    targets: dict[str, torch.Tensor]
    make_env: Callable[..., object]      # make_env(tools=None, n_envs=None, seed=None) -> batched env
    actor: object
    critic: object
    recurrent: object
    synergy: object | None
    manifest: dict
    n_postures: int


def _container(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def human_grasps(cfg: DictConfig, tools: list[str]) -> tuple[TensorDict, list[str], dict]:
    """Grasps on ``tools`` (ContactPose if ``contactpose_root`` is set, else the demonstrations)."""
    if cfg.contactpose_root:
        objects = list(cfg.contactpose_objects or [])
        if len(objects) != len(tools):
            raise ValueError(f"contactpose_objects={objects}: give one ContactPose object per tool {tools} "
                             f"(the training tools, then {list(CATEGORIES)} and any variants)")
        grasps, names = load_contactpose(cfg.contactpose_root, objects)
        order = [names.index(o) for o in objects]
        grasps[OBJECT_ID] = torch.as_tensor(order)[grasps[OBJECT_ID]]
        return grasps, tools, {"source": "contactpose", "root": str(cfg.contactpose_root), "objects": objects}
    d = cfg.demonstrations
    grasps, names = generate_demonstrations(tools, d.n_participants, d.grasps_per_session, d.consistency, seed=cfg.seed)
    return grasps, names, {"source": "procedural demonstrations (synthetic)", **_container(d), "seed": cfg.seed}


def setup(cfg: DictConfig, run_dir: Path | None = None) -> Setup:
    from tasks.tog import make_tog_env
    from torchrl.envs import SerialEnv

    hand = instantiate(cfg.hand)
    physics = instantiate(cfg.physics)
    train_tools = list(cfg.task.task.tools)
    eval_tools = [v.name for t in train_tools for v in variants(tool(t).category)] if cfg.eval.variants else []
    # The synergy learns from the grasps on all three training tools (the thesis: all of ContactPose),
    # never from the unseen variants.
    demo_tools = list(dict.fromkeys(train_tools + list(CATEGORIES) + eval_tools))
    grasps, names, manifest = human_grasps(cfg, demo_tools)
    targets = grasp_targets(grasps, names, seed=cfg.seed)
    retarget = instantiate(cfg.retarget, _partial_=True)(hand=hand)
    seen = torch.tensor([names.index(t) for t in dict.fromkeys(train_tools + list(CATEGORIES))])
    train_rows = torch.isin(grasps[OBJECT_ID], seen)
    postures = TensorDict({"posture": retarget(grasps["keypoints"][train_rows])}, batch_size=[int(train_rows.sum())])
    kind = cfg.policy.action_space
    synergy = None
    if kind in ("pca", "vae"):
        synergy = instantiate(cfg.policy.synergy[kind], hand=hand).fit(postures, seed=cfg.seed, progress=False)
        if run_dir is not None:
            synergy.save(Path(run_dir) / "synergy")
    head = build_action_head(kind, hand, synergy, cfg.policy.latent_margin)
    task_kwargs = _container(cfg.task.task)
    task_kwargs["robot"] = _container(cfg.robot)

    def make_env(tools=None, n_envs=None, seed=None, recurrent=None):
        kwargs = {**task_kwargs, "tools": list(tools or train_tools)}
        n = int(n_envs or cfg.train.n_envs)
        base = int(cfg.seed if seed is None else seed)

        def one(i):
            return lambda: make_tog_env(kwargs, hand=hand, physics=physics, hand_action=head, targets=targets,
                                        episode_steps=cfg.task.episode_steps, seed=base * 1000 + i)
        env = SerialEnv(n, [one(i) for i in range(n)])
        if recurrent is not None:
            env = env.append_transform(recurrent.make_tensordict_primer())
        return env

    probe = make_tog_env(task_kwargs, hand=hand, physics=physics, hand_action=head, targets=targets,
                         episode_steps=cfg.task.episode_steps, seed=0)
    obs_dim = probe.observation_spec["observation"].shape[-1]
    act_dim = probe.action_spec.shape[-1]
    probe.close()
    p = cfg.policy
    actor, critic, recurrent = build_actor_critic(obs_dim, act_dim, rnn=p.rnn, rnn_hidden=p.rnn_hidden, mlp=list(p.mlp),
                                                  critic_mlp=list(p.critic_mlp), init_scale=p.init_scale)
    base_make_env = make_env

    def make_env_primed(tools=None, n_envs=None, seed=None):
        return base_make_env(tools, n_envs, seed, recurrent)

    manifest.update({"n_grasps": int(grasps.batch_size[0]), "tools": names,
                     "targets": {k: v.tolist() for k, v in targets.items()}})
    return Setup(hand, head, targets, make_env_primed, actor, critic, recurrent, synergy, manifest, int(postures.batch_size[0]))


def dry_run(s: Setup, cfg: DictConfig) -> dict:
    """Build an env, check its specs, roll the policy, run one PPO update, validate the collector config."""
    from torchrl.envs.utils import check_env_specs

    env = s.make_env(n_envs=2)
    check_env_specs(env)
    with torch.no_grad():
        data = env.rollout(cfg.task.episode_steps, s.actor, break_when_any_done=False)
    ppo = PPO(s.actor, s.critic, **{**_container(cfg.ppo), "epochs": 1})  # one pass is enough to check it
    losses = ppo.update(data)
    env.close()
    kwargs = collector_kwargs(cfg.collector.backend, cfg.collector.num_collectors, _container(cfg.collector.options))
    note = "built here" if cfg.collector.backend == "direct" else "validated against torchrl.collectors.Collector, not launched"
    if cfg.collector.backend in DISTRIBUTED:
        import importlib.util

        module = {"ray": "ray", "submitit": "submitit"}.get(cfg.collector.backend)
        if module and importlib.util.find_spec(module) is None:
            note += f"; `{module}` is not installed here"
    return {"obs_dim": int(data["observation"].shape[-1]), "action_dim": int(data["action"].shape[-1]),
            "actor_parameters": count_parameters(s.actor), "critic_parameters": count_parameters(s.critic),
            "losses": losses, "collector": {**kwargs, "note": note},
            "frames_per_batch": int(cfg.train.n_envs) * int(cfg.train.steps_per_batch),
            "iterations": int(cfg.train.iterations), "n_envs": int(cfg.train.n_envs),
            "action_space": cfg.policy.action_space, "robot": cfg.robot.kind}


class _Random(torch.nn.Module):
    """Uniform actions in [-1, 1] (the baseline policy)."""

    def __init__(self, dim: int):
        super().__init__()
        self.dim = dim

    def forward(self, td):
        td["action"] = torch.rand(td.batch_size + (self.dim,)) * 2 - 1
        return td


def _write_csv(path: Path, rows: list[dict]) -> Path:
    def write(f):
        text = [",".join(rows[0])] + [",".join(f"{r[k]}" for k in rows[0]) for r in rows]
        f.write(("\n".join(text) + "\n").encode())
    return atomic_write(path, write)


def run(s: Setup, cfg: DictConfig, run_dir: Path, logger) -> dict:
    """Random baseline, PPO training (curve.csv, checkpoints), final evaluation, plots; returns metrics."""
    from tensorsyn.rl.report import plot_curves, plot_target_distances

    tr, ev = cfg.train, cfg.eval
    eval_env = s.make_env(n_envs=ev.n_envs, seed=cfg.seed + 10_000)
    metrics: dict = {"action_space": cfg.policy.action_space, "latent_dim": int(cfg.policy.latent_dim) if s.synergy else None,
                     "observe_category": bool(cfg.task.task.observe_category), "robot": cfg.robot.kind,
                     "tools": list(cfg.task.task.tools), "seed": int(cfg.seed), "n_envs": int(tr.n_envs),
                     "iterations": int(tr.iterations), "n_postures": s.n_postures}
    if ev.random_baseline:
        rand = evaluate(eval_env, _Random(s.head.dim + (6 if cfg.task.task.rotation else 3)), ev.episodes,
                        cfg.task.episode_steps, deterministic=False)
        metrics["random"] = summarize(rand)
    rows: list[dict] = []
    ppo = PPO(s.actor, s.critic, **_container(cfg.ppo))
    t0 = time.perf_counter()

    def checkpoint(tag: str):
        state = {"actor": s.actor.state_dict(), "critic": s.critic.state_dict(), **ppo.state_dict()}
        atomic_write(run_dir / f"checkpoint_{tag}.pt", lambda f: torch.save(state, f))

    def on_iteration(i: int, frames: int, stats: dict):
        row = {"iteration": i, "frames": frames, "seconds": round(time.perf_counter() - t0, 2), **stats}
        if tr.eval_every and (i + 1) % tr.eval_every == 0:
            row.update({f"eval_{k}": v for k, v in summarize(evaluate(eval_env, s.actor, ev.n_envs, cfg.task.episode_steps)).items()})
        rows.append(row)
        for k, v in stats.items():
            if isinstance(v, float) and math.isfinite(v):
                logger.log_scalar(f"train/{k}", v, step=frames)
        if tr.checkpoint_every and (i + 1) % tr.checkpoint_every == 0:
            checkpoint("last")
            _write_csv(run_dir / "curve.csv", rows)

    frames = train(lambda: s.make_env(), ppo, frames_per_batch=int(tr.n_envs) * int(tr.steps_per_batch),
                   iterations=int(tr.iterations), on_iteration=on_iteration, progress=cfg.progress, seed=cfg.seed,
                   max_seconds=60 * float(tr.max_minutes) if tr.max_minutes else None,
                   collector=collector_kwargs(cfg.collector.backend, cfg.collector.num_collectors, _container(cfg.collector.options)))
    metrics["train_seconds"] = time.perf_counter() - t0
    metrics["frames"] = frames
    metrics["env_steps_per_second_training"] = frames / metrics["train_seconds"]
    checkpoint("last")
    _write_csv(run_dir / "curve.csv", rows)
    final = evaluate(eval_env, s.actor, ev.episodes, cfg.task.episode_steps)
    metrics["trained"] = summarize(final)
    metrics.update({k: metrics["trained"][k] for k in ("success_rate", "lift_rate", "mean_return")})
    np.savez(run_dir / "eval_outcomes.npz", **final)
    eval_env.close()
    if ev.variants:
        metrics["variants"] = {}
        for t in cfg.task.task.tools:
            for v in variants(tool(t).category):
                env = s.make_env(tools=[v.name], n_envs=ev.n_envs, seed=cfg.seed + 20_000)
                metrics["variants"][v.name] = summarize(evaluate(env, s.actor, ev.episodes, cfg.task.episode_steps))
                env.close()
    for k, v in metrics["trained"].items():
        logger.log_scalar(f"eval/{k}", float(v), step=frames)
    plot_curves({"trained": rows}, run_dir / "curve.png", random=metrics.get("random"))
    plot_target_distances(final, run_dir / "target_distances.png", title=", ".join(cfg.task.task.tools))
    metrics["categories"], metrics["intents"] = list(CATEGORIES), list(INTENTS)
    return metrics
