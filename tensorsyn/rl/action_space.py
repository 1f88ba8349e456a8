"""Hand action heads (``conf/action/``: joint, pca, vae): a policy action in [-1, 1]^d -> a posture.

* :class:`JointActionHead`: one action per actuated joint, mapped linearly onto its limits (the
  thesis' baseline).
* :class:`SynergyActionHead` (pca, vae): a latent point of a synergy model trained on the
  retargeted human grasps (:meth:`fit`), mapped onto the box the training grasps span in latent
  space (plus ``margin`` of its size on each side) and decoded. The policy never sees the
  decoder, so every action space gets the same policy network and PPO.

A head is built with the hand (Hydra partial), then :meth:`HandActionHead.fit` on the postures.
It is a TensorDict module (``hand_action`` -> ``posture``, remapped by ``set_keys``); the env calls the
tensor mapping :meth:`HandActionHead.to_posture` every step, which checks the action's width (a
synergy head's latent width) and names the key.

Every head holds the hand's ``fixed_joints`` (the Shadow's two wrist joints) at 0: the arm's 6-DoF
palm pose owns the wrist's orientation, so no head gets orientation DoFs the others lack (the
retargeted human grasps leave the wrist unset, so a synergy head could not command it anyway).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from tensorsyn.contracts import KeyContract, check_present
from tensorsyn.data.schema import POSTURE
from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.hands.spec import HandSpec

HAND_ACTION = "hand_action"  # the hand's slice of the policy action, in [-1, 1]^dim


class HandActionHead(KeyContract, TensorDictModuleBase):
    """Base: ``dim`` action entries in [-1, 1] -> ``posture`` [..., n_joints] within the joint limits."""

    dim: int
    name: str
    latent_dim: int | None = None

    @dataclasses.dataclass
    class _AcceptedKeys:
        action: NestedKey = HAND_ACTION
        posture: NestedKey = POSTURE

    def __init__(self, hand: HandSpec):
        super().__init__()
        self._init_keys()
        self.hand = hand
        self.register_buffer("limits", joint_limits(hand))
        coupled = {hand.joint_index(j): (hand.joint_index(c["driver"]), float(c["ratio"])) for j, c in dict(hand.coupled).items()}
        self.register_buffer("coupled", torch.tensor(list(coupled), dtype=torch.long))
        self.register_buffer("driver", torch.tensor([d for d, _ in coupled.values()], dtype=torch.long))
        self.register_buffer("ratio", torch.tensor([r for _, r in coupled.values()]))
        self.register_buffer("held", torch.tensor([hand.joint_index(j) for j in hand.fixed_joints], dtype=torch.long),
                             persistent=False)  # from the hand spec: not part of what a checkpoint holds

    def _keys_in_out(self):
        return [self.tensor_keys.action], [self.tensor_keys.posture]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        check_present(tensordict, self.in_keys, f"{self.name} action head")
        return tensordict.set(self.tensor_keys.posture, self.to_posture(tensordict.get(self.tensor_keys.action)))

    @torch.no_grad()
    def to_posture(self, action: torch.Tensor) -> torch.Tensor:
        """Actions [..., dim] (clamped to [-1, 1]) -> postures [..., n_joints] (rad)."""
        if action.ndim == 0 or action.shape[-1] != self.dim:
            what = f"the {self.name} synergy's latent width" if self.latent_dim is not None else "its free joints"
            raise ValueError(f"{self.name} action head: {self.tensor_keys.action!r} has shape {list(action.shape)}; "
                             f"expected a last dimension of {self.dim} ({what}), entries in [-1, 1]")
        return self._decode(action)

    def _decode(self, action: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def fit(self, postures: TensorDict, seed: int) -> "HandActionHead":
        """Learn from the retargeted human postures (nothing to learn for the joint head)."""
        return self

    def save(self, directory: Path) -> None:
        """Write what :meth:`fit` learnt (nothing for the joint head)."""

    def couple(self, posture: torch.Tensor) -> torch.Tensor:
        """``hand.apply_coupling`` with precomputed indices (it runs every env step), the held
        (``fixed_joints``) joints at 0."""
        posture = posture.clone()
        posture[..., self.coupled] = self.ratio * posture[..., self.driver]
        posture[..., self.held] = 0.0
        return posture

    def clip(self, posture: torch.Tensor) -> torch.Tensor:
        return torch.maximum(torch.minimum(posture, self.limits[:, 1]), self.limits[:, 0])


class JointActionHead(HandActionHead):
    """Every joint that is neither coupled to another nor held (``fixed_joints``) gets its own action."""

    name = "joint"

    def __init__(self, hand: HandSpec):
        super().__init__(hand)
        dependent = set(self.coupled.tolist()) | set(self.held.tolist())
        self.register_buffer("free", torch.tensor([i for i in range(hand.n_joints) if i not in dependent]))
        self.dim = len(self.free)

    def _decode(self, action: torch.Tensor) -> torch.Tensor:
        lo, hi = self.limits[self.free, 0], self.limits[self.free, 1]
        posture = torch.zeros(action.shape[:-1] + (self.hand.n_joints,), dtype=self.limits.dtype)
        posture[..., self.free] = lo + (action.clamp(-1, 1) + 1) / 2 * (hi - lo)
        return self.couple(posture)


class SynergyActionHead(HandActionHead):
    """An (unconditioned) synergy model's latent space as the hand's action space.

    ``model`` is the synergy model's factory (``conf/model/*.yaml`` as a partial), called with the hand.
    """

    def __init__(self, hand: HandSpec, model: Callable[..., object], margin: float = 0.1):
        super().__init__(hand)
        self.model = model(hand=hand)
        if self.model.conditioned:
            raise ValueError(f"{self.model.name} is conditioned on {self.model.condition_keys}: use an unconditioned synergy")
        self.name = self.model.name
        self.dim = self.latent_dim = self.model.latent_dim
        self.margin = margin
        self.register_buffer("low", torch.full((self.dim,), float("nan")))
        self.register_buffer("high", torch.full((self.dim,), float("nan")))

    def fit(self, postures: TensorDict, seed: int) -> "SynergyActionHead":
        """Fit the synergy model; the action box is the training grasps' latent box plus the margin."""
        self.model.fit(postures, seed=seed, progress=False)
        span = (self.model.latent_high - self.model.latent_low).clamp_min(1e-3)
        self.low = (self.model.latent_low - self.margin * span).to(self.low.dtype)
        self.high = (self.model.latent_high + self.margin * span).to(self.high.dtype)
        return self

    def save(self, directory: Path) -> None:
        self.model.save(Path(directory))

    def _decode(self, action: torch.Tensor) -> torch.Tensor:
        if torch.isnan(self.low).any():
            raise RuntimeError(f"{self.name} action head: call fit(postures, seed) before decoding actions")
        z = self.low + (action.clamp(-1, 1).to(self.low.dtype) + 1) / 2 * (self.high - self.low)
        return self.clip(self.couple(self.model.decode(z)))
