"""The MLP every neural synergy component is built from (encoders, decoders, back-constraints)."""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn
from torchrl.modules import MLP


def mlp(in_features: int, out_features: int, hidden: Sequence[int]) -> MLP:
    """ELU MLP: smooth activations give smooth latent-to-posture maps (what the smoothness metric rewards).

    torchrl's MLP concatenates several inputs on the last dim, so ``net(z, condition)`` conditions it.
    """
    return MLP(in_features=in_features, out_features=out_features, num_cells=list(hidden), activation_class=nn.ELU)


def inputs(x: torch.Tensor, condition: torch.Tensor | None) -> tuple[torch.Tensor, ...]:
    """Arguments for an MLP that is conditioned only when a condition exists."""
    return (x,) if condition is None else (x, condition)
