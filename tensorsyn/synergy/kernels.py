"""The squared-exponential kernel shared by the GP-LVM and its RBF back-constraint."""

from __future__ import annotations

import torch


def squared_distances(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """[..., n, m] squared Euclidean distances (expanded form: differentiable at zero distance)."""
    d = a.pow(2).sum(-1, keepdim=True) + b.pow(2).sum(-1).unsqueeze(-2) - 2 * a @ b.transpose(-1, -2)
    return d.clamp_min(0)


def rbf(a: torch.Tensor, b: torch.Tensor, lengthscale: torch.Tensor, variance: torch.Tensor | float = 1.0):
    """variance * exp(-|a - b|^2 / (2 lengthscale^2)); ``lengthscale`` scalar or per input dim (ARD)."""
    return variance * torch.exp(-0.5 * squared_distances(a / lengthscale, b / lengthscale))
