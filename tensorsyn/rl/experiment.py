"""One chapter-6 experiment from built components: human grasps -> targets + synergy -> env -> PPO.

:class:`TogExperiment` takes what Hydra built (the env factory ``tasks.tog.make_tog_env`` as a
partial, the action head, actor-critic, PPO and collector factories, the human-grasp source) and
plain settings; it never imports ``tasks``. :meth:`TogExperiment.setup` builds the grasp targets,
fits the action head on the retargeted grasps and builds actor and critic; :meth:`run` evaluates a
random policy, trains, evaluates the trained policy (and the unseen variants) and writes the
curves; :meth:`dry_run` checks the pieces with one PPO update.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
from tensordict import TensorDict

from tensorsyn.data.contactpose import OBJECT_ID, load_contactpose
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.rl.action_space import HandActionHead
from tensorsyn.rl.policy import count_parameters
from tensorsyn.rl.ppo import evaluate, summarize, train
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.runs import atomic_write
from tensorsyn.tools import CATEGORIES, INTENTS, tool, variants

log = logging.getLogger(__name__)


def human_grasps(tools: Sequence[str], *, seed: int, demonstrations: dict, contactpose_root: str | None = None,
                 contactpose_objects: Sequence[str] | None = None) -> tuple[TensorDict, list[str], dict]:
    """Grasps on ``tools`` (ContactPose if ``contactpose_root`` is set, else the demonstrations), names, manifest."""
    if contactpose_root:
        objects = list(contactpose_objects or [])
        if len(objects) != len(tools):
            raise ValueError(f"grasps.contactpose_objects={objects}: give one ContactPose object per tool {list(tools)} "
                             f"(the training tools, then {list(CATEGORIES)} and any variants)")
        grasps, names = load_contactpose(contactpose_root, objects)
        order = [names.index(o) for o in objects]
        grasps[OBJECT_ID] = torch.as_tensor(order)[grasps[OBJECT_ID]]
        return grasps, list(tools), {"source": "contactpose", "root": str(contactpose_root), "objects": objects}
    d = dict(demonstrations)
    grasps, names = generate_demonstrations(list(tools), d["n_participants"], d["grasps_per_session"], d["consistency"], seed=seed)
    return grasps, names, {"source": "procedural demonstrations (synthetic)", **d, "seed": seed}


@dataclass
class Training:
    """``train:`` of conf/tog.yaml."""

    n_envs: int
    steps_per_batch: int
    iterations: int
    max_minutes: float | None
    eval_every: int
    checkpoint_every: int


@dataclass
class Evaluation:
    """``eval:`` of conf/tog.yaml."""

    episodes: int
    n_envs: int
    random_baseline: bool
    variants: bool


class _Random(torch.nn.Module):
    """Uniform actions in [-1, 1] (the baseline policy)."""

    def __init__(self, dim: int):
        super().__init__()
        self.dim = dim

    def forward(self, td):
        td["action"] = torch.rand(td.batch_size + (self.dim,)) * 2 - 1
        return td


def _write_csv(path: Path, rows: list[dict]) -> Path:
    keys = list(dict.fromkeys(k for r in rows for k in r))

    def write(f):
        text = [",".join(keys)] + [",".join(f"{r.get(k, '')}" for k in keys) for r in rows]
        f.write(("\n".join(text) + "\n").encode())
    return atomic_write(path, write)


class TogExperiment:
    """Chapter 6 from built components (see the module docstring); ``tools`` are the training tools."""

    def __init__(self, *, hand, physics, env: Callable, action: Callable[..., HandActionHead], policy: Callable,
                 ppo: Callable, collector: Callable, retarget: Callable, grasps: Callable, tools: Sequence[str],
                 episode_steps: int, train: Training, eval: Evaluation, seed: int, progress: bool = True):
        self.hand, self.physics, self.env_factory = hand, physics, env
        self.action_factory, self.policy_factory, self.ppo_factory = action, policy, ppo
        self.collector, self.retarget, self.grasp_source = collector, retarget, grasps
        self.tools, self.episode_steps = list(tools), int(episode_steps)
        self.train_cfg, self.eval_cfg, self.seed, self.progress = train, eval, int(seed), progress

    def setup(self, run_dir: Path | None = None) -> "TogExperiment":
        """Human grasps -> targets; retargeted postures -> the fitted action head; actor and critic."""
        eval_tools = [v.name for t in self.tools for v in variants(tool(t).category)] if self.eval_cfg.variants else []
        # The synergy learns from the grasps on all three training tools (the thesis: all of ContactPose),
        # never from the unseen variants.
        demo_tools = list(dict.fromkeys(self.tools + list(CATEGORIES) + eval_tools))
        grasps, names, self.manifest = self.grasp_source(demo_tools)
        self.targets = grasp_targets(grasps, names, seed=self.seed)
        retarget = self.retarget(hand=self.hand)
        seen = torch.tensor([names.index(t) for t in dict.fromkeys(self.tools + list(CATEGORIES))])
        rows = torch.isin(grasps[OBJECT_ID], seen)
        postures = TensorDict({"posture": retarget(grasps["keypoints"][rows])}, batch_size=[int(rows.sum())])
        self.n_postures = int(postures.batch_size[0])
        self.head = self.action_factory(hand=self.hand).fit(postures, seed=self.seed)
        if run_dir is not None:
            self.head.save(Path(run_dir) / "synergy")
        probe = self._one_env(seed=0)
        obs_dim = probe.observation_spec["observation"].shape[-1]
        self.act_dim = probe.action_spec.shape[-1]
        task = probe.base_env.composer_env.task
        self.robot, self.observe_category = task.robot.name, "category" in task.observation_keys
        probe.close()
        self.policy = self.policy_factory(obs_dim, self.act_dim)
        self.actor, self.critic = self.policy.actor, self.policy.critic
        self.manifest.update({"n_grasps": int(grasps.batch_size[0]), "tools": names,
                              "targets": {k: v.tolist() for k, v in self.targets.items()}})
        return self

    def _one_env(self, seed: int, tools=None):
        return self.env_factory(hand=self.hand, physics=self.physics, hand_action=self.head, targets=self.targets,
                                episode_steps=self.episode_steps, seed=seed, tools=tools)

    def make_env(self, tools=None, n_envs: int | None = None, seed: int | None = None):
        """``n_envs`` (default ``train.n_envs``) envs in one batch, each with its own seed."""
        from torchrl.envs import SerialEnv

        n = int(n_envs or self.train_cfg.n_envs)
        base = self.seed if seed is None else int(seed)
        env = SerialEnv(n, [lambda i=i: self._one_env(base * 1000 + i, tools) for i in range(n)])
        primer = self.policy.primer()
        return env if primer is None else env.append_transform(primer)

    def dry_run(self) -> dict:
        """Build an env, check its specs, roll the policy, run one PPO update."""
        from torchrl.envs.utils import check_env_specs

        env = self.make_env(n_envs=2)
        check_env_specs(env)
        with torch.no_grad():
            data = env.rollout(self.episode_steps, self.actor, break_when_any_done=False)
        ppo = self.ppo_factory(self.actor, self.critic)
        ppo.epochs = 1  # one pass is enough to check it
        losses = ppo.update(data)
        env.close()
        return {"obs_dim": int(data["observation"].shape[-1]), "action_dim": int(data["action"].shape[-1]),
                "actor_parameters": count_parameters(self.actor), "critic_parameters": count_parameters(self.critic),
                "losses": losses, "frames_per_batch": self.train_cfg.n_envs * self.train_cfg.steps_per_batch,
                "iterations": self.train_cfg.iterations, "n_envs": self.train_cfg.n_envs,
                "action_space": self.head.name, "robot": self.robot}

    def run(self, run_dir: Path, logger) -> dict:
        """Random baseline, PPO training (curve.csv, checkpoints), final evaluation, plots; returns metrics."""
        from tensorsyn.rl.report import plot_curves, plot_target_distances

        tr, ev, run_dir = self.train_cfg, self.eval_cfg, Path(run_dir)
        eval_env = self.make_env(n_envs=ev.n_envs, seed=self.seed + 10_000)
        metrics: dict = {"action_space": self.head.name, "latent_dim": self.head.latent_dim,
                         "observe_category": self.observe_category, "robot": self.robot,
                         "tools": self.tools, "seed": self.seed, "n_envs": tr.n_envs,
                         "iterations_planned": tr.iterations, "n_postures": self.n_postures}
        if ev.random_baseline:
            rand = evaluate(eval_env, _Random(self.act_dim), ev.episodes, self.episode_steps, deterministic=False)
            metrics["random"] = summarize(rand)
        rows: list[dict] = []
        ppo = self.ppo_factory(self.actor, self.critic)
        t0 = time.perf_counter()

        def checkpoint(tag: str):
            state = {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(), **ppo.state_dict()}
            atomic_write(run_dir / f"checkpoint_{tag}.pt", lambda f: torch.save(state, f))

        def on_iteration(i: int, frames: int, stats: dict):
            row = {"iteration": i, "frames": frames, "seconds": round(time.perf_counter() - t0, 2), **stats}
            if tr.eval_every and (i + 1) % tr.eval_every == 0:
                row.update({f"eval_{k}": v for k, v in summarize(evaluate(eval_env, self.actor, ev.n_envs, self.episode_steps)).items()})
            rows.append(row)
            for k, v in stats.items():
                if isinstance(v, float) and math.isfinite(v):
                    logger.log_scalar(f"train/{k}", v, step=frames)
            if tr.checkpoint_every and (i + 1) % tr.checkpoint_every == 0:
                checkpoint("last")
                _write_csv(run_dir / "curve.csv", rows)

        frames, done = train(lambda: self.make_env(), ppo, frames_per_batch=tr.n_envs * tr.steps_per_batch,
                             iterations=tr.iterations, on_iteration=on_iteration, progress=self.progress, seed=self.seed,
                             max_seconds=60 * float(tr.max_minutes) if tr.max_minutes else None, collector=self.collector)
        if done < tr.iterations:
            log.warning("train.max_minutes=%s stopped training after %d of %d iterations (%d frames)",
                        tr.max_minutes, done, tr.iterations, frames)
        metrics.update({"train_seconds": time.perf_counter() - t0, "frames": frames, "iterations": done,
                        "time_capped": done < tr.iterations})
        metrics["env_steps_per_second_training"] = frames / metrics["train_seconds"]
        checkpoint("last")
        _write_csv(run_dir / "curve.csv", rows)
        final = evaluate(eval_env, self.actor, ev.episodes, self.episode_steps)
        metrics["trained"] = summarize(final)
        metrics.update({k: metrics["trained"][k] for k in ("success_rate", "lift_rate", "mean_return")})
        np.savez(run_dir / "eval_outcomes.npz", **final)
        eval_env.close()
        if ev.variants:
            metrics["variants"] = {}
            for t in self.tools:
                for v in variants(tool(t).category):
                    env = self.make_env(tools=[v.name], n_envs=ev.n_envs, seed=self.seed + 20_000)
                    metrics["variants"][v.name] = summarize(evaluate(env, self.actor, ev.episodes, self.episode_steps))
                    env.close()
        for k, v in metrics["trained"].items():
            logger.log_scalar(f"eval/{k}", float(v), step=frames)
        plot_curves({"trained": rows}, run_dir / "curve.png", random=metrics.get("random"))
        plot_target_distances(final, run_dir / "target_distances.png", title=", ".join(self.tools))
        metrics["categories"], metrics["intents"] = list(CATEGORIES), list(INTENTS)
        return metrics


__all__ = ["TogExperiment", "Training", "Evaluation", "human_grasps"]
