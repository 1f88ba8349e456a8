"""Back-constraints of the BC-GP-LVM: latent points as a function X = g(Y) of the postures.

Lawrence & Quinonero-Candela (2006): constraining the latent points to a smooth function of the
data keeps postures that are close in joint space close in latent space, and gives the GP-LVM an
encoder for free. The thesis compares a linear map, an MLP and RBF kernel regression.
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from tensorsyn.synergy.kernels import rbf, squared_distances
from tensorsyn.synergy.nets import mlp

KINDS = ("linear", "mlp", "rbf")


class RBFBackConstraint(nn.Module):
    """x = sum_m a_m k(y, y_m): kernel regression over the training postures y_m.

    The kernel width is fixed before training, as a fraction of the median pairwise distance of the
    training postures, so it is scale free; only the weights a_m are learnt.
    """

    def __init__(self, n_train: int, n_in: int, n_out: int, width: float):
        super().__init__()
        self.width = float(width)
        self.register_buffer("centres", torch.zeros(n_train, n_in))
        self.register_buffer("lengthscale", torch.ones(()))
        self.weight = nn.Parameter(torch.zeros(n_train, n_out))

    def set_centres(self, y: torch.Tensor) -> None:
        """Put the kernel centres on the training postures and fix the kernel width from them."""
        self.centres.copy_(y)
        d2 = squared_distances(y, y)
        pairs = d2[torch.triu_indices(len(y), len(y), offset=1).unbind()]
        median = pairs.median().sqrt() if len(pairs) else torch.ones(())
        self.lengthscale.fill_(self.width * float(median.clamp_min(1e-6)))

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        return rbf(y, self.centres, self.lengthscale) @ self.weight


def back_constraint(kind: str, n_in: int, n_out: int, n_train: int, hidden: Sequence[int], width: float) -> nn.Module:
    """The ``kind`` back-constraint mapping n_in-dimensional postures to n_out latent dims."""
    if kind == "linear":
        return nn.Linear(n_in, n_out)
    if kind == "mlp":
        return mlp(n_in, n_out, hidden)
    if kind == "rbf":
        return RBFBackConstraint(n_train, n_in, n_out, width)
    raise ValueError(f"unknown back-constraint {kind!r}; choose one of {KINDS}")
