"""PCA synergies (Santello et al.): the linear baseline, in closed form."""

from __future__ import annotations

import torch

from tensorsyn.synergy.base import SynergyModel


class PCA(SynergyModel):
    """Principal components of the centred postures by SVD; encode projects, decode back-projects."""

    name = "pca"

    def __init__(self, hand, latent_dim: int = 2):
        super().__init__(hand, latent_dim)

    def _build(self, n_train: int, condition_dim: int) -> None:
        self.register_buffer("components", torch.zeros(self.hand.n_joints, self.latent_dim))
        self.register_buffer("explained_variance", torch.zeros(self.latent_dim))  # normalised units

    def _fit(self, y, c, *, logger, progress) -> None:
        _, s, vh = torch.linalg.svd(y.double(), full_matrices=False)
        k = min(self.latent_dim, len(s))  # fewer grasps than latent dims: the rest stay zero
        self.components[:, :k] = vh[:k].T.float()
        self.explained_variance[:k] = (s[:k] ** 2 / len(y)).float()
        if logger is not None:
            logger.log_scalar(f"{self.name}/explained_variance_ratio", float((s[:k] ** 2).sum() / (s**2).sum()))

    def _encode(self, y, c):
        return y @ self.components, None

    def _decode(self, z, c):
        return z @ self.components.T
