"""Hand action heads (``policy.action_space=joint|pca|vae``): a policy action in [-1, 1]^d -> a posture.

* ``joint``: one action per actuated joint, mapped linearly onto its limits (the thesis' baseline).
* ``pca`` / ``vae``: a latent point of a synergy model trained on the retargeted human grasps,
  mapped onto the box the training grasps span in latent space (plus ``margin`` of its size on
  each side) and decoded. The policy never sees the decoder, so every action space gets the same
  policy network and PPO.
"""

from __future__ import annotations

import torch
from torch import nn

from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.hands.spec import HandSpec


class HandActionHead(nn.Module):
    """Base: ``dim`` action entries in [-1, 1] -> ``posture`` [..., n_joints] within the joint limits."""

    dim: int

    def __init__(self, hand: HandSpec):
        super().__init__()
        self.hand = hand
        self.register_buffer("limits", joint_limits(hand))
        coupled = {hand.joint_index(j): (hand.joint_index(c["driver"]), float(c["ratio"])) for j, c in dict(hand.coupled).items()}
        self.register_buffer("coupled", torch.tensor(list(coupled), dtype=torch.long))
        self.register_buffer("driver", torch.tensor([d for d, _ in coupled.values()], dtype=torch.long))
        self.register_buffer("ratio", torch.tensor([r for _, r in coupled.values()]))

    def couple(self, posture: torch.Tensor) -> torch.Tensor:
        """``hand.apply_coupling`` with precomputed indices (it runs every env step)."""
        posture = posture.clone()
        posture[..., self.coupled] = self.ratio * posture[..., self.driver]
        return posture

    def clip(self, posture: torch.Tensor) -> torch.Tensor:
        return torch.maximum(torch.minimum(posture, self.limits[:, 1]), self.limits[:, 0])


class JointActionHead(HandActionHead):
    """Every joint that is not coupled to another gets its own action."""

    name = "joint"

    def __init__(self, hand: HandSpec):
        super().__init__(hand)
        coupled = set(self.coupled.tolist())
        self.register_buffer("free", torch.tensor([i for i in range(hand.n_joints) if i not in coupled]))
        self.dim = len(self.free)

    @torch.no_grad()
    def forward(self, action: torch.Tensor) -> torch.Tensor:
        lo, hi = self.limits[self.free, 0], self.limits[self.free, 1]
        posture = torch.zeros(action.shape[:-1] + (self.hand.n_joints,), dtype=self.limits.dtype)
        posture[..., self.free] = lo + (action.clamp(-1, 1) + 1) / 2 * (hi - lo)
        return self.couple(posture)


class SynergyActionHead(HandActionHead):
    """A trained (unconditioned) synergy model's latent space as the hand's action space."""

    def __init__(self, hand: HandSpec, model, margin: float = 0.1):
        super().__init__(hand)
        if model.conditioned:
            raise ValueError(f"{model.name} is conditioned on {model.condition_keys}: use an unconditioned synergy")
        self.model = model
        self.name = model.name
        self.dim = model.latent_dim
        span = (model.latent_high - model.latent_low).clamp_min(1e-3)
        self.register_buffer("low", model.latent_low - margin * span)
        self.register_buffer("high", model.latent_high + margin * span)

    @torch.no_grad()
    def forward(self, action: torch.Tensor) -> torch.Tensor:
        z = self.low + (action.clamp(-1, 1).to(self.low.dtype) + 1) / 2 * (self.high - self.low)
        return self.clip(self.couple(self.model.decode(z)))


def build_action_head(kind: str, hand: HandSpec, model=None, margin: float = 0.1) -> HandActionHead:
    """``joint`` needs no model; ``pca`` / ``vae`` need the fitted synergy model."""
    if kind == "joint":
        return JointActionHead(hand)
    if kind in ("pca", "vae"):
        if model is None:
            raise ValueError(f"policy.action_space={kind!r} needs a fitted synergy model")
        return SynergyActionHead(hand, model, margin)
    raise ValueError(f"policy.action_space={kind!r}: expected joint, pca or vae")
