"""Back-constrained GP-LVM synergies (thesis 3.2.1, after Romero et al. / Lawrence 2006), in plain torch.

Latent points X = g(Y) of the centred, normalised postures Y are a back-constraint (``linear``,
``mlp`` or ``rbf``); g and the kernel hyperparameters maximise the GP marginal likelihood
log N(Y | 0, K(X, X) + noise I), one RBF-ARD kernel shared by all joints. Encode is g; decode is
the GP posterior mean K(z, X) (K + noise I)^-1 Y. The kernel algebra runs in float64 so the
Cholesky factorisation stays stable when the learnt noise is small.
"""

from __future__ import annotations

import math
from typing import Sequence

import torch
from torch import nn

from tensorsyn.synergy.backconstraint import KINDS, RBFBackConstraint, back_constraint
from tensorsyn.synergy.base import SynergyModel
from tensorsyn.synergy.kernels import rbf
from tensorsyn.synergy.training import optimize

JITTER = 1e-6


class GaussianNLL(torch.autograd.Function):
    """-log N(Y | 0, K), summed over the columns of Y, with the closed-form gradient wrt K.

    dNLL/dK = (D K^-1 - a a^T) / 2 with a = K^-1 Y costs one Cholesky inverse; autograd through
    the Cholesky factorisation costs several times more at the GP-LVM's sizes.
    """

    @staticmethod
    def forward(ctx, k: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        chol = torch.linalg.cholesky(k)
        alpha = torch.cholesky_solve(y, chol)
        ctx.save_for_backward(chol, alpha)
        n, d = y.shape
        return d * chol.diagonal().log().sum() + 0.5 * (y * alpha).sum() + 0.5 * n * d * math.log(2 * math.pi)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        chol, alpha = ctx.saved_tensors
        grad_k = 0.5 * (alpha.shape[-1] * torch.cholesky_inverse(chol) - alpha @ alpha.T)
        return grad * grad_k, None


class BCGPLVM(SynergyModel):
    """GP-LVM whose latent points are a back-constraint of the postures; trained by marginal likelihood.

    Training first fits g to the PCA coordinates (a standard GP-LVM initialisation, which avoids
    the poor local optima of a random start), then maximises the marginal likelihood full batch.
    """

    def __init__(
        self,
        hand,
        latent_dim: int = 2,
        back_constraint: str = "mlp",
        hidden: Sequence[int] = (32,),
        rbf_width: float = 0.5,
        epochs: int = 300,
        pretrain_epochs: int = 200,
        lr: float = 0.01,
        noise_floor: float = 1e-4,
    ):
        super().__init__(hand, latent_dim)
        if back_constraint not in KINDS:
            raise ValueError(f"unknown back_constraint {back_constraint!r}; choose one of {KINDS}")
        self.back_constraint = str(back_constraint)
        self.hidden = [int(h) for h in hidden]
        self.rbf_width = float(rbf_width)
        self.epochs = int(epochs)
        self.pretrain_epochs = int(pretrain_epochs)
        self.lr = float(lr)
        self.noise_floor = float(noise_floor)

    @property
    def name(self) -> str:
        return f"bcgplvm_{self.back_constraint}"

    def _build(self, n_train: int, condition_dim: int) -> None:
        n_joints, k = self.hand.n_joints, self.latent_dim
        self.mapping = back_constraint(self.back_constraint, n_joints, k, n_train, self.hidden, self.rbf_width)
        self.log_lengthscale = nn.Parameter(torch.zeros(k))
        self.log_variance = nn.Parameter(torch.zeros(()))
        self.log_noise = nn.Parameter(torch.tensor(math.log(0.1)))
        self.register_buffer("train_latent", torch.zeros(n_train, k, dtype=torch.float64))
        self.register_buffer("alpha", torch.zeros(n_train, n_joints, dtype=torch.float64))  # (K + noise I)^-1 Y

    def _kernel(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return rbf(a, b, self.log_lengthscale.exp().double(), self.log_variance.exp().double())

    def _noise(self) -> torch.Tensor:
        return self.log_noise.exp().double() + self.noise_floor

    def _covariance(self, x: torch.Tensor) -> torch.Tensor:
        """K(X, X) + noise I of the training latent points."""
        return self._kernel(x, x) + (self._noise() + JITTER) * torch.eye(len(x), dtype=x.dtype)

    def _negative_log_likelihood(self, y: torch.Tensor) -> torch.Tensor:
        """-log N(Y | 0, K + noise I) per matrix entry, with the D joints independent given X."""
        return GaussianNLL.apply(self._covariance(self.mapping(y).double()), y.double()) / y.numel()

    def _fit(self, y, c, *, logger, progress) -> None:
        if isinstance(self.mapping, RBFBackConstraint):
            self.mapping.set_centres(y)
        _, _, vh = torch.linalg.svd(y, full_matrices=False)
        x0 = y @ vh[: self.latent_dim].T
        x0 = x0 / x0.std(0).clamp_min(1e-6)  # unit-variance principal coordinates
        common = dict(batch_size=None, lr=self.lr, logger=logger, progress=progress)
        optimize(self.mapping.parameters(), lambda rows: {"loss": (self.mapping(y[rows]) - x0[rows]).pow(2).mean()},
                 len(y), epochs=self.pretrain_epochs, name=f"{self.name}/pretrain", **common)
        # The marginal likelihood does not factorise over rows: every step uses the full data set.
        optimize(self.parameters(), lambda rows: {"loss": self._negative_log_likelihood(y)},
                 len(y), epochs=self.epochs, name=self.name, **common)
        with torch.no_grad():
            x = self.mapping(y).double()
            self.train_latent.copy_(x)
            self.alpha.copy_(torch.cholesky_solve(y.double(), torch.linalg.cholesky(self._covariance(x))))

    def _encode(self, y, c):
        return self.mapping(y), None

    def _decode(self, z, c):
        return (self._kernel(z.to(self.alpha.dtype), self.train_latent) @ self.alpha).to(z.dtype)
