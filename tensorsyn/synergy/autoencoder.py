"""Neural synergies: auto-encoder, VAE (thesis 3.1.2) and conditional VAE (thesis 3.1.3).

The three share the encoder/decoder MLPs and the training loop; the VAE adds a Gaussian encoder and
the KL term of the ELBO; the cVAE is a VAE whose encoder and decoder both see the condition.
Losses are on normalised postures; the reconstruction term is the squared Euclidean joint error.
"""

from __future__ import annotations

from typing import Sequence

import torch

from tensorsyn.data.schema import OBJECT_SHAPE, OBJECT_SIZE
from tensorsyn.synergy.base import SynergyModel
from tensorsyn.synergy.nets import gaussian_posterior, inputs, kl_to_prior, mlp
from tensorsyn.synergy.training import optimize


class AE(SynergyModel):
    """Deterministic auto-encoder trained on the mean squared reconstruction error."""

    name = "ae"

    def __init__(
        self,
        hand,
        latent_dim: int = 2,
        condition_keys: Sequence[str] = (),
        hidden: Sequence[int] = (64, 64),
        epochs: int = 300,
        batch_size: int = 64,
        lr: float = 1e-3,
        standardize_condition: bool = False,
    ):
        super().__init__(hand, latent_dim, condition_keys, standardize_condition)
        self.hidden = [int(h) for h in hidden]
        self.epochs = int(epochs)
        self.batch_size = int(batch_size)
        self.lr = float(lr)

    def _encoder_outputs(self) -> int:
        return self.latent_dim

    def _build(self, n_train: int, condition_dim: int) -> None:
        n_joints = self.hand.n_joints
        self.encoder_net = mlp(n_joints + condition_dim, self._encoder_outputs(), self.hidden)
        self.decoder_net = mlp(self.latent_dim + condition_dim, n_joints, self.hidden[::-1])

    def _encode(self, y, c):
        return self.encoder_net(*inputs(y, c)), None

    def _decode(self, z, c):
        return self.decoder_net(*inputs(z, c))

    def _reconstruction(self, z, y, c) -> torch.Tensor:
        return (self._decode(z, c) - y).pow(2).sum(-1).mean()

    def _loss(self, y, c) -> dict[str, torch.Tensor]:
        loss = self._reconstruction(self._encode(y, c)[0], y, c)
        return {"loss": loss}

    def _fit(self, y, c, *, logger, progress) -> None:
        optimize(
            self.parameters(),
            lambda rows: self._loss(y[rows], None if c is None else c[rows]),
            len(y),
            epochs=self.epochs,
            batch_size=self.batch_size,
            lr=self.lr,
            name=self.name,
            logger=logger,
            progress=progress,
        )


class VAE(AE):
    """Gaussian encoder q(z|q) and the ELBO: reconstruction + ``kl_weight`` * KL(q(z|q) || N(0, I))."""

    name = "vae"

    def __init__(self, hand, latent_dim: int = 2, condition_keys: Sequence[str] = (), kl_weight: float = 0.05, **kwargs):
        super().__init__(hand, latent_dim, condition_keys, **kwargs)
        self.kl_weight = float(kl_weight)

    def _encoder_outputs(self) -> int:
        return 2 * self.latent_dim

    def _encode(self, y, c):
        return gaussian_posterior(self.encoder_net(*inputs(y, c)))

    def _loss(self, y, c) -> dict[str, torch.Tensor]:
        loc, scale = self._encode(y, c)
        reconstruction = self._reconstruction(loc + scale * torch.randn_like(loc), y, c)
        kl = kl_to_prior(loc, scale)
        return {"loss": reconstruction + self.kl_weight * kl, "reconstruction": reconstruction, "kl": kl}


class CVAE(VAE):
    """VAE whose encoder and decoder are both conditioned (default: object shape and size, thesis 3.2.1)."""

    name = "cvae"

    def __init__(
        self, hand, latent_dim: int = 2, condition_keys: Sequence[str] = (OBJECT_SHAPE, OBJECT_SIZE), **kwargs
    ):
        super().__init__(hand, latent_dim, condition_keys, **kwargs)
