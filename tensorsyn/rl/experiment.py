"""One chapter-6 experiment from built components: human grasps -> targets + synergy -> env -> PPO.

:class:`TogExperiment` takes what Hydra built (the env factory of ``conf/env/`` as a partial,
``tasks.tog_batched.make_batched_tog_env`` or ``tasks.tog.make_tog_envs``; the action head, actor-critic,
PPO and collector factories, the human-grasp source) and plain settings; it never imports ``tasks``. :meth:`TogExperiment.setup` builds the grasp targets,
fits the action head on the retargeted grasps and builds actor and critic; :meth:`run` evaluates a
random policy, trains with a periodic deterministic evaluation (``train.eval_every``; the best
checkpoint is kept), evaluates the best and the last policy on ``eval.episodes`` episodes (and the
unseen variants with the best) and writes the curves; a run dir with ``checkpoint_last.pt``
resumes (``train.resume``); :meth:`dry_run` checks the pieces with one PPO update.
"""

from __future__ import annotations

import logging
import math
import resource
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
from tensorsyn.rl.ppo import evaluate, summarize as _summarize, train
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.runs import atomic_write, atomic_write_text, json_text, read_metrics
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
    resume: bool


@dataclass
class Evaluation:
    """``eval:`` of conf/tog.yaml."""

    episodes: int
    periodic_episodes: int
    n_envs: int
    random_baseline: bool
    variants: bool


def summarize(outcome: dict) -> dict:
    return _summarize(outcome, INTENTS, CATEGORIES)


def _score(summary: dict) -> tuple[float, float]:
    """Best checkpoint: the highest success rate (the thesis' measure), then the higher oriented share."""
    share = summary["oriented_share"]
    return summary["success_rate"], share if math.isfinite(share) else 0.0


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
        probe = self._envs(1, seed=0)
        obs_dim = probe.observation_spec["observation"].shape[-1]
        self.act_dim = probe.action_spec.shape[-1]
        task = probe.base_env.task
        self.robot, self.observe_category = task.robot.name, "category" in task.observation_keys
        probe.close()
        self.policy = self.policy_factory(obs_dim, self.act_dim)
        self.actor, self.critic = self.policy.actor, self.policy.critic
        self.manifest.update({"n_grasps": int(grasps.batch_size[0]), "tools": names,
                              "targets": {k: v.tolist() for k, v in self.targets.items()}})
        return self

    def _envs(self, n: int, seed: int, tools=None):
        return self.env_factory(hand=self.hand, physics=self.physics, hand_action=self.head, targets=self.targets,
                                episode_steps=self.episode_steps, n_envs=n, seed=seed, tools=tools)

    def make_env(self, tools=None, n_envs: int | None = None, seed: int | None = None):
        """``n_envs`` (default ``train.n_envs``) worlds in one batch (world i seeded ``seed * 1000 + i``)."""
        env = self._envs(int(n_envs or self.train_cfg.n_envs), self.seed if seed is None else int(seed), tools)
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
        """Random baseline, PPO training (curve.csv, checkpoints), final evaluations, plots; returns metrics."""
        from tensorsyn.rl.report import plot_curves, plot_target_distances

        tr, ev, run_dir = self.train_cfg, self.eval_cfg, Path(run_dir)
        eval_env = self.make_env(n_envs=ev.n_envs, seed=self.seed + 10_000)
        metrics: dict = {"measures": "success = lifted; oriented share among successes", "action_space": self.head.name,
                         "latent_dim": self.head.latent_dim, "observe_category": self.observe_category, "robot": self.robot,
                         "tools": self.tools, "seed": self.seed, "n_envs": tr.n_envs,
                         "iterations_planned": tr.iterations, "n_postures": self.n_postures}
        random_path = run_dir / "random_baseline.json"
        if ev.random_baseline and tr.resume and random_path.is_file():  # a resumed run keeps its first measurement
            metrics["random"] = read_metrics(random_path)
        elif ev.random_baseline:
            rand = evaluate(eval_env, _Random(self.act_dim), ev.episodes, self.episode_steps, deterministic=False)
            metrics["random"] = summarize(rand)
            atomic_write_text(random_path, json_text(metrics["random"]))
        ppo = self.ppo_factory(self.actor, self.critic)
        rows, state = self._resume(run_dir, ppo) if tr.resume else ([], {"iteration": 0, "frames": 0, "best": None})
        t0 = time.perf_counter() - state.get("seconds", 0.0)

        def save(tag: str, i: int, frames: int):
            blob = {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(), "ppo": ppo.state_dict(),
                    "iteration": i, "frames": frames, "best": state["best"], "seconds": time.perf_counter() - t0}
            atomic_write(run_dir / f"checkpoint_{tag}.pt", lambda f: torch.save(blob, f))

        def on_iteration(i: int, frames: int, stats: dict):
            row = {"iteration": i, "frames": frames, "seconds": round(time.perf_counter() - t0, 2), **stats}
            if tr.eval_every and (i + 1) % tr.eval_every == 0:
                summary = summarize(evaluate(eval_env, self.actor, ev.periodic_episodes, self.episode_steps))
                row.update({f"eval_{k}": summary[k] for k in ("success_rate", "oriented_share", "mean_return")})
                if state["best"] is None or _score(summary) > tuple(state["best"]["score"]):
                    state["best"] = {"iteration": i + 1, "frames": frames, "score": list(_score(summary))}
                    save("best", i + 1, frames)
            rows.append(row)
            for k, v in stats.items():
                if isinstance(v, float) and math.isfinite(v):
                    logger.log_scalar(f"train/{k}", v, step=frames)
            if tr.checkpoint_every and (i + 1) % tr.checkpoint_every == 0:
                save("last", i + 1, frames)
                _write_csv(run_dir / "curve.csv", rows)

        frames, done = train(lambda: self.make_env(), ppo, frames_per_batch=tr.n_envs * tr.steps_per_batch,
                             iterations=tr.iterations, on_iteration=on_iteration, progress=self.progress, seed=self.seed,
                             max_seconds=60 * float(tr.max_minutes) if tr.max_minutes else None, collector=self.collector,
                             start_iteration=state["iteration"], start_frames=state["frames"])
        if done < tr.iterations:
            log.warning("train.max_minutes=%s stopped training after %d of %d iterations (%d frames); "
                        "train.resume=true with the same run dir continues it", tr.max_minutes, done, tr.iterations, frames)
        metrics.update({"train_seconds": time.perf_counter() - t0, "frames": frames, "iterations": done,
                        "time_capped": done < tr.iterations,
                        "diverging_steps": int(sum(r.get("diverging_steps", 0) for r in rows)),  # in training, over `frames`
                        # the policy's entropy over training (nats per action dim; ppo.min_entropy stops a run below it)
                        "entropy_per_dim_min": min((r["entropy_per_dim"] for r in rows if "entropy_per_dim" in r), default=None),
                        "entropy_per_dim_last": rows[-1].get("entropy_per_dim") if rows else None})
        metrics["env_steps_per_second_training"] = frames / max(metrics["train_seconds"], 1e-9)
        save("last", done, frames)
        if rows:
            _write_csv(run_dir / "curve.csv", rows)
        last = evaluate(eval_env, self.actor, ev.episodes, self.episode_steps)
        metrics["last"] = summarize(last)
        final, metrics["best_iteration"] = last, done
        if state["best"] is not None and (run_dir / "checkpoint_best.pt").is_file():
            best = torch.load(run_dir / "checkpoint_best.pt", weights_only=True)
            self.actor.load_state_dict(best["actor"])
            final, metrics["best_iteration"] = evaluate(eval_env, self.actor, ev.episodes, self.episode_steps), best["iteration"]
        metrics["trained"] = summarize(final)  # the best checkpoint's (the last one's without periodic evaluation)
        metrics.update({k: metrics["trained"][k] for k in ("success_rate", "oriented_share", "mean_return")})
        np.savez(run_dir / "eval_outcomes.npz", **final)
        eval_env.close()
        if ev.variants:
            metrics["variants"] = {}
            for t in self.tools:
                for v in variants(tool(t).category):
                    env = self.make_env(tools=[v.name], n_envs=ev.n_envs, seed=self.seed + 20_000)
                    metrics["variants"][v.name] = summarize(evaluate(env, self.actor, ev.episodes, self.episode_steps))
                    env.close()
        for k in ("success_rate", "oriented_share", "mean_return"):
            logger.log_scalar(f"eval/{k}", float(metrics["trained"][k]), step=frames)
        who = (self.head.name + (f" d{self.head.latent_dim}" if self.head.latent_dim else "")
               + f", tools {', '.join(self.tools)}, seed {self.seed}")
        plot_curves({"trained": rows}, run_dir / "curve.png", f"TOG training: {who}", random=metrics.get("random"))
        plot_target_distances(final, run_dir / "target_distances.png",
                              title=f"Grasp point distance to the use and handoff targets: {who}")
        metrics["categories"], metrics["intents"] = list(CATEGORIES), list(INTENTS)
        # CPU seconds (user + system) of this process since it started, setup included, and of its finished
        # children (the collector workers of collector=process, joined at the end of training)
        metrics["cpu_seconds"] = sum(u.ru_utime + u.ru_stime for u in map(resource.getrusage, (resource.RUSAGE_SELF,
                                                                                                resource.RUSAGE_CHILDREN)))
        return metrics

    def _resume(self, run_dir: Path, ppo) -> tuple[list[dict], dict]:
        """Curve rows and counters from ``checkpoint_last.pt`` + ``curve.csv``; nothing there: a fresh start."""
        path = run_dir / "checkpoint_last.pt"
        if not path.is_file():
            log.info("train.resume: no %s, starting fresh", path)
            return [], {"iteration": 0, "frames": 0, "best": None}
        blob = torch.load(path, weights_only=True)
        self.actor.load_state_dict(blob["actor"])
        self.critic.load_state_dict(blob["critic"])
        ppo.load_state_dict(blob["ppo"])
        rows = []
        if (run_dir / "curve.csv").is_file():
            from tensorsyn.rl.report import read_curve

            rows = [r for r in read_curve(run_dir / "curve.csv") if r["iteration"] < blob["iteration"]]
        log.info("train.resume: %s at iteration %d (%d frames)", path, blob["iteration"], blob["frames"])
        return rows, {k: blob[k] for k in ("iteration", "frames", "best", "seconds")}


__all__ = ["TogExperiment", "Training", "Evaluation", "human_grasps"]
