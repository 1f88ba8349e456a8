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


class EntropyCollapse(RuntimeError):
    """The policy's entropy fell below ``ppo.min_entropy``: the run stops instead of training on."""


class PPO:
    """Clipped PPO on a recurrent actor and an MLP critic; :meth:`update` trains on one batch.

    The loss is TorchRL's: ``loss_entropy = -entropy_coeff * entropy`` is added to the total, so
    minimising it raises the entropy. ``min_entropy`` (nats per action dimension, TorchRL's estimate
    of the tanh-squashed policy's entropy) is the collapse guard: an update whose mean entropy falls
    below it raises :class:`EntropyCollapse`. The policy's std floor (``policy.min_scale``) keeps the
    Gaussian from collapsing; the guard catches what the floor cannot (means driven deep into the
    tanh's saturation). None: no guard.
    """

    LOGGED = ("loss_objective", "loss_critic", "loss_entropy", "entropy", "kl_approx", "clip_fraction")

    def __init__(self, actor, critic, *, lr: float = 3e-4, gamma: float = 0.99, lmbda: float = 0.95,
                 clip_epsilon: float = 0.2, entropy_coeff: float = 1e-3, critic_coeff: float = 0.5,
                 epochs: int = 8, minibatches: int = 2, max_grad_norm: float = 1.0, min_entropy: float | None = -3.0):
        if entropy_coeff < 0:
            raise ValueError(f"ppo.entropy_coeff={entropy_coeff} must be >= 0 (a negative one rewards collapse)")
        self.actor, self.critic = actor, critic
        self.advantage = GAE(gamma=gamma, lmbda=lmbda, value_network=critic, average_gae=True)
        self.loss = ClipPPOLoss(actor, critic, clip_epsilon=clip_epsilon, entropy_coeff=entropy_coeff,
                                critic_coeff=critic_coeff, normalize_advantage=False, loss_critic_type="smooth_l1")
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=lr)
        self.epochs, self.minibatches, self.max_grad_norm = epochs, minibatches, max_grad_norm
        self.min_entropy = min_entropy

    def update(self, data: TensorDictBase) -> dict[str, float]:
        """PPO epochs over ``data`` [n_envs, T]; minibatches split the environments. Returns the means
        over the minibatches of the losses, the entropy (also per action dimension), the approximate
        KL to the behaviour policy and the fraction of clipped ratios."""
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
                for k in self.LOGGED:
                    sums[k] = sums.get(k, 0.0) + float(terms[k].detach().float().mean())
                steps += 1
        out = {k: v / steps for k, v in sums.items()}
        out["entropy_per_dim"] = out["entropy"] / data["action"].shape[-1]
        if self.min_entropy is not None and not out["entropy_per_dim"] >= self.min_entropy:
            raise EntropyCollapse(f"policy entropy {out['entropy_per_dim']:.3f} nats per action dimension "
                                  f"({out['entropy']:.3f} over {data['action'].shape[-1]}) fell below ppo.min_entropy="
                                  f"{self.min_entropy}: the policy collapsed (raise policy.min_scale or ppo.entropy_coeff)")
        return out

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
    backend, or one of :mod:`tensorsyn.rl.collectors`). ``max_seconds`` stops after the iteration that
    crosses that wall-clock budget. A resumed run starts at ``start_iteration`` / ``start_frames``.
    An :class:`EntropyCollapse` stops training with the iteration it happened at. Returns (frames,
    iterations done), both totals.
    """
    start = time.perf_counter()
    remaining = iterations - start_iteration
    frames, done = start_frames, start_iteration
    if remaining <= 0:
        return frames, done
    threads = torch.get_num_threads()  # TorchRL's process collectors raise it when they shut down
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
            try:
                stats.update(ppo.update(data))
            except EntropyCollapse as e:
                e.add_note(f"at iteration {i} ({frames} frames); checkpoint_last.pt holds the last policy saved before it")
                raise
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
        torch.set_num_threads(threads)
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


__all__ = ["PPO", "EntropyCollapse", "train", "evaluate", "summarize", "episode_stats", "wilson_interval"]
