"""PPO wiring with TorchRL: a collector, GAE, the clipped loss, minibatches of whole trajectories.

The actor is recurrent, so a minibatch is a set of environments' full [T] rollouts (never shuffled
steps) and the loss runs the recurrent layer in recurrent mode over them, starting from the
states the collector stored. Episode statistics (return, lift, success) are read at the steps
where episodes ended, so they are the task's own outcome, not a proxy.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs import ExplorationType, set_exploration_type
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

def episode_stats(data: TensorDictBase) -> dict[str, float]:
    """Mean return, lift and success over the episodes that ended in ``data`` (NaN if none did)."""
    done = data["next", "done"].squeeze(-1)
    n = int(done.sum())
    out = {"episodes": float(n), "reward_per_step": float(data["next", "reward"].mean())}
    for key, name in (("episode_reward", "return"), ("lifted", "lift_rate"), ("success", "success_rate")):
        out[name] = float(data["next", key].squeeze(-1)[done].float().mean()) if n else float("nan")
    return out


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


def train(make_env: Callable, ppo: PPO, *, frames_per_batch: int, iterations: int, collector: Callable,
          on_iteration: Callable[[int, int, dict], None] | None = None, progress: bool = True, seed: int = 0,
          max_seconds: float | None = None):
    """Collect ``iterations`` batches and update after each; ``on_iteration(i, frames, stats)`` logs.

    ``collector`` is a TorchRL collector factory (``conf/collector/*.yaml``: ``Collector`` with its
    backend). ``max_seconds`` stops after the iteration that crosses that wall-clock budget; the
    return value is (frames, iterations done).
    """
    start = time.perf_counter()
    coll = collector(make_env, ppo.actor, frames_per_batch=frames_per_batch, total_frames=frames_per_batch * iterations)
    coll.set_seed(seed)
    frames, done = 0, 0
    bar = tqdm(total=iterations, desc="ppo", disable=not progress)
    try:
        for i, data in enumerate(coll):
            if data.batch_dims == 1:  # a single env: [T] -> [1, T]
                data = data.unsqueeze(0)
            frames += data.numel()
            stats = episode_stats(data)
            stats.update(ppo.update(data))
            coll.update_policy_weights_()
            bar.update(1)
            bar.set_postfix(ret=f"{stats['return']:.2f}", lift=f"{stats['lift_rate']:.2f}", refresh=False)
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
    repeat until ``n_episodes`` are in. Keys: return, lifted, success, target_distances [n, 2],
    intent, category (indices).
    """
    out: dict[str, list] = {k: [] for k in ("return", "lifted", "success", "target_distances", "intent", "category")}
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
            t = int(ends[0])
            step = r[e, t]
            out["return"].append(float(step["next", "episode_reward"]))
            out["lifted"].append(float(step["next", "lifted"]))
            out["success"].append(float(step["next", "success"]))
            out["target_distances"].append(step["next", "target_distances"].numpy())
            out["intent"].append(int(step["intent"].argmax()))
            out["category"].append(int(step["category"].argmax()))
    return {k: np.asarray(v[:n_episodes]) for k, v in out.items()}


def summarize(outcome: dict[str, np.ndarray]) -> dict[str, float]:
    return {"episodes": int(len(outcome["return"])), "mean_return": float(outcome["return"].mean()),
            "lift_rate": float(outcome["lifted"].mean()), "success_rate": float(outcome["success"].mean())}


__all__ = ["PPO", "train", "evaluate", "summarize", "episode_stats"]
