"""PPO wiring with TorchRL: a collector, GAE, the clipped loss, minibatches of whole trajectories.

The actor is recurrent, so a minibatch is a set of environments' full [T] rollouts (never shuffled
steps) and the loss runs the recurrent layer in recurrent mode over them, starting from the
states the collector stored. Episode statistics (return, success = lifted, orientation) are read
at the steps where episodes ended, so they are the task's own outcome, not a proxy.
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.envs import ExplorationType, set_exploration_type
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from tensorsyn.stats import wilson_interval


def episode_stats(data: TensorDictBase) -> dict[str, float]:
    """Mean return, success (lifted) rate and the oriented share of the successes over the episodes
    that ended in ``data`` (NaN if none did / none succeeded)."""
    done = data["next", "done"].squeeze(-1)
    n = int(done.sum())
    out = {"episodes": float(n), "reward_per_step": float(data["next", "reward"].mean())}
    ret, success, oriented = (data["next", k].squeeze(-1)[done].float() for k in ("episode_reward", "success", "oriented"))
    out["return"] = float(ret.mean()) if n else float("nan")
    out["success_rate"] = float(success.mean()) if n else float("nan")
    out["oriented_share"] = float(oriented[success > 0].mean()) if success.sum() else float("nan")
    out["diverging_steps"] = float(data["next", "diverged"].sum())
    return out


def ray_collector(create_env_fn: Callable, policy, *, frames_per_batch: int, total_frames: int, address: str | None,
                  num_collectors: int, cpus_per_collector: float, memory_per_collector: float, sync: bool,
                  local_cpus: int | None = None) -> Collector:
    """TorchRL's Ray collection (``collector=ray``): ``num_collectors`` remote workers, each with its own
    batch of environments, policy weights sent from here after every update. With ``sync`` the workers
    share ``frames_per_batch`` (each rolls its envs for a share of the steps) and train() gets them stacked.

    ``address`` None starts a local Ray cluster in this process (``local_cpus`` CPUs; None: all);
    ``auto`` or ``ray://head:10001`` joins a running one (e.g. started by ``ray start`` in a SLURM job).
    """
    init = {"address": address, "ignore_reinit_error": True, "include_dashboard": False, "log_to_driver": False}
    if address is None:
        init.update({"num_cpus": local_cpus, "object_store_memory": 200 * 1024**2})
    return Collector(create_env_fn, policy, backend="ray", num_collectors=num_collectors, sync=sync,
                     frames_per_batch=frames_per_batch, total_frames=total_frames,
                     backend_options={"ray_init_config": init,
                                      "remote_configs": {"num_cpus": cpus_per_collector, "num_gpus": 0,
                                                         "memory": memory_per_collector}})


class PPO:
    """Clipped PPO on a recurrent actor and an MLP critic; :meth:`update` trains on one batch."""

    def __init__(self, actor, critic, *, lr: float = 3e-4, gamma: float = 0.99, lmbda: float = 0.95,
                 clip_epsilon: float = 0.2, entropy_coeff: float = 1e-3, critic_coeff: float = 0.5,
                 epochs: int = 8, minibatches: int = 2, max_grad_norm: float = 1.0):
        self.actor, self.critic = actor, critic
        self.advantage = GAE(gamma=gamma, lmbda=lmbda, value_network=critic, average_gae=True)
        self.loss = ClipPPOLoss(actor, critic, clip_epsilon=clip_epsilon, entropy_coeff=entropy_coeff,
                                critic_coeff=critic_coeff, normalize_advantage=False, loss_critic_type="smooth_l1")
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=lr)
        self.epochs, self.minibatches, self.max_grad_norm = epochs, minibatches, max_grad_norm

    def update(self, data: TensorDictBase) -> dict[str, float]:
        """PPO epochs over ``data`` [n_envs, T]; minibatches split the environments."""
        if data.batch_dims != 2:
            raise ValueError(f"PPO.update takes rollouts [n_envs, T], got batch size {list(data.batch_size)}")
        with torch.no_grad():
            self.advantage(data)
        n_envs = data.batch_size[0]
        sums: dict[str, float] = {}
        steps = 0
        for _ in range(self.epochs):
            for rows in torch.randperm(n_envs).chunk(min(self.minibatches, n_envs)):
                with set_recurrent_mode(True):
                    terms = self.loss(data[rows])
                total = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
                self.optim.zero_grad(set_to_none=True)
                total.backward()
                torch.nn.utils.clip_grad_norm_(self.loss.parameters(), self.max_grad_norm)
                self.optim.step()
                for k in ("loss_objective", "loss_critic", "loss_entropy", "entropy"):
                    if k in terms.keys():
                        sums[k] = sums.get(k, 0.0) + float(terms[k].detach())
                steps += 1
        return {k: v / steps for k, v in sums.items()}

    def state_dict(self) -> dict:
        return {"loss": self.loss.state_dict(), "optim": self.optim.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.optim.load_state_dict(state["optim"])


def train(make_env: Callable, ppo: PPO, *, frames_per_batch: int, iterations: int, collector: Callable,
          on_iteration: Callable[[int, int, dict], None] | None = None, progress: bool = True, seed: int = 0,
          max_seconds: float | None = None, start_iteration: int = 0, start_frames: int = 0):
    """Collect batches up to ``iterations`` and update after each; ``on_iteration(i, frames, stats)`` logs.

    ``collector`` is a TorchRL collector factory (``conf/collector/*.yaml``: ``Collector`` with its
    backend). ``max_seconds`` stops after the iteration that crosses that wall-clock budget. A resumed
    run starts at ``start_iteration`` / ``start_frames``. Returns (frames, iterations done), both totals.
    """
    start = time.perf_counter()
    remaining = iterations - start_iteration
    frames, done = start_frames, start_iteration
    if remaining <= 0:
        return frames, done
    coll = collector(make_env, ppo.actor, frames_per_batch=frames_per_batch, total_frames=frames_per_batch * remaining)
    coll.set_seed(seed + start_iteration)
    bar = tqdm(total=iterations, initial=start_iteration, desc="ppo", disable=not progress)
    try:
        for i, data in enumerate(coll, start=start_iteration):
            if data.batch_dims == 1:  # a single env: [T] -> [1, T]
                data = data.unsqueeze(0)
            elif data.batch_dims > 2:  # several workers' [n_envs, T] batches stacked: [workers * n_envs, T]
                data = data.reshape(-1, data.shape[-1])
            frames += data.numel()
            stats = episode_stats(data)
            stats.update(ppo.update(data))
            coll.update_policy_weights_()
            bar.update(1)
            bar.set_postfix(ret=f"{stats['return']:.2f}", success=f"{stats['success_rate']:.2f}", refresh=False)
            done = i + 1
            if on_iteration is not None:
                on_iteration(i, frames, stats)
            if max_seconds is not None and time.perf_counter() - start > max_seconds:
                break
    finally:
        bar.close()
        coll.shutdown()
    return frames, done


@torch.no_grad()
def evaluate(env, policy, n_episodes: int, episode_steps: int, deterministic: bool = True) -> dict[str, np.ndarray]:
    """Per-episode outcome arrays over ``n_episodes`` on a batched ``env`` (each env runs whole episodes).

    The first episode end of each env in a rollout of ``episode_steps`` is its outcome; rollouts
    repeat until ``n_episodes`` are in. Keys: return, success (lifted), oriented, target_distances
    [n, 2] (grasp point to the use / handoff target), intent, category (indices).
    """
    out: dict[str, list] = {k: [] for k in ("return", "success", "oriented", "target_distances", "intent", "category")}
    mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    while len(out["return"]) < n_episodes:
        with set_exploration_type(mode):
            r = env.rollout(episode_steps, policy, break_when_any_done=False)
        r = r if r.batch_dims == 2 else r.unsqueeze(0)
        done = r["next", "done"].squeeze(-1)
        for e in range(r.batch_size[0]):
            ends = done[e].nonzero().flatten()
            if len(ends) == 0:
                continue
            step = r[e, int(ends[0])]
            out["return"].append(float(step["next", "episode_reward"]))
            out["success"].append(float(step["next", "success"]))
            out["oriented"].append(float(step["next", "oriented"]))
            out["target_distances"].append(step["next", "target_distances"].numpy())
            out["intent"].append(int(step["intent"].argmax()))
            out["category"].append(int(step["category"].argmax()))
    return {k: np.asarray(v[:n_episodes]) for k, v in out.items()}


def _rate(mask: np.ndarray) -> float:
    return float(mask.mean()) if mask.size else float("nan")


def summarize(outcome: dict[str, np.ndarray], intents: Sequence[str], categories: Sequence[str]) -> dict:
    """The thesis' measures: success = lifted (Table 6.1, with its 95% interval); orientation = among the
    successful episodes, the share whose grasp point is nearer the intent's target, per intent and
    per object category (Figures 6.7, 6.9). NaN where no episode of that kind succeeded."""
    success, oriented = outcome["success"] > 0, outcome["oriented"] > 0
    n = int(len(success))
    out = {"episodes": n, "mean_return": float(outcome["return"].mean()), "success_rate": _rate(success),
           "success_ci95": list(wilson_interval(int(success.sum()), n)), "successes": int(success.sum()),
           "oriented_share": _rate(oriented[success])}
    for i, name in enumerate(intents):
        out[f"oriented_{name}"] = _rate(oriented[success & (outcome["intent"] == i)])
        out[f"successes_{name}"] = int((success & (outcome["intent"] == i)).sum())
    out["by_category"] = {}
    for c in sorted(set(outcome["category"].tolist())):
        here = outcome["category"] == c
        row = {"episodes": int(here.sum()), "success_rate": _rate(success[here])}
        for i, name in enumerate(intents):
            row[f"oriented_{name}"] = _rate(oriented[success & here & (outcome["intent"] == i)])
        out["by_category"][categories[c]] = row
    return out


__all__ = ["PPO", "ray_collector", "train", "evaluate", "summarize", "episode_stats", "wilson_interval"]
