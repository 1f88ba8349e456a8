"""What every neural synergy component is built from: the MLP (encoders, decoders, back-constraints)
and the Gaussian posterior of the variational models (the synergy VAE/cVAE and the sampler's cVAE
stages share it, so both optimise the same ELBO terms)."""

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


MIN_SCALE = 1e-4  # keeps the posterior's log-density finite


def gaussian_posterior(encoded: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(loc, scale) of a diagonal Gaussian q(z|x) from an encoder output [..., 2 * latent_dim]."""
    loc, raw_scale = encoded.chunk(2, dim=-1)
    return loc, nn.functional.softplus(raw_scale) + MIN_SCALE


def kl_to_prior(loc: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """Batch mean of KL(N(loc, scale^2) || N(0, I)), the ELBO's regulariser."""
    return (0.5 * (loc.pow(2) + scale.pow(2) - 1) - scale.log()).sum(-1).mean()


def inputs(x: torch.Tensor, condition: torch.Tensor | None) -> tuple[torch.Tensor, ...]:
    """Arguments for an MLP that is conditioned only when a condition exists."""
    return (x,) if condition is None else (x, condition)
