"""von Mises-Fisher distribution on the unit quaternion sphere S^3 (the rotation sampler's head).

Exact sampling with Wood's (1994) rejection algorithm and the log-density for training. The
sample is drawn around the north pole e1 = (1, 0, 0, 0) and reflected onto the mean direction with
a Householder reflection; the reflection is undefined when the mean *is* e1 (the identity rotation,
docs/simulation.md), where no reflection is needed, so it is skipped there instead of returning
NaN. Quaternions q and -q are the same rotation: :func:`log_prob` can take the antipodally
symmetric mixture 0.5 vMF(q | mu) + 0.5 vMF(q | -mu), so a mean may converge to either sign.
"""

from __future__ import annotations

import math

import torch

P = 4  # dimension of the embedding space of S^3
MIN_KAPPA = 1e-4
PROPOSALS = 4


def log_normalizer(kappa: torch.Tensor) -> torch.Tensor:
    """log C_4(kappa) = log kappa - 2 log(2 pi) - log I_1(kappa), stable for large kappa (i1e)."""
    kappa = kappa.clamp(min=MIN_KAPPA)
    return kappa.log() - 2 * math.log(2 * math.pi) - (torch.special.i1e(kappa).log() + kappa)


def mean_resultant(kappa: torch.Tensor) -> torch.Tensor:
    """A_4(kappa) = E[mu . x] = I_2(kappa) / I_1(kappa) (the known first moment)."""
    kappa = kappa.clamp(min=MIN_KAPPA)
    i0, i1 = torch.special.i0e(kappa), torch.special.i1e(kappa)
    return (i0 - 2.0 / kappa * i1) / i1


def log_prob(x: torch.Tensor, mu: torch.Tensor, kappa: torch.Tensor, antipodal: bool = True) -> torch.Tensor:
    """Log-density [...] of unit vectors ``x`` [..., 4] under vMF(mu [..., 4], kappa [...])."""
    kappa = kappa.clamp(min=MIN_KAPPA)
    dot = (x * mu).sum(-1)
    if antipodal:
        return log_normalizer(kappa) + torch.logaddexp(kappa * dot, -kappa * dot) - math.log(2.0)
    return log_normalizer(kappa) + kappa * dot


def _wood_w(kappa: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """The component w = mu . x, by Wood's rejection sampler (batched, all rows accepted)."""
    m = P - 1
    b = m / (2 * kappa + torch.sqrt(4 * kappa ** 2 + m ** 2))  # (-2k + sqrt(4k^2 + m^2)) / m, no cancellation
    x0 = (1 - b) / (1 + b)
    c = kappa * x0 + m * torch.log(1 - x0 ** 2)
    w = torch.empty_like(kappa)
    todo = torch.ones_like(kappa, dtype=torch.bool)
    while todo.any():  # PROPOSALS candidates per row and round: usually one round for all rows
        rows = torch.nonzero(todo).flatten()
        n = len(rows)
        z = _beta_half(n * PROPOSALS, kappa.dtype, generator).reshape(n, PROPOSALS)
        u = torch.rand(n, PROPOSALS, dtype=kappa.dtype, generator=generator)
        bb, xx, cc, kk = (t[rows, None] for t in (b, x0, c, kappa))
        cand = (1 - (1 + bb) * z) / (1 - (1 - bb) * z)
        ok = kk * cand + m * torch.log(1 - xx * cand) - cc >= torch.log(u)
        hit = ok.any(-1)
        first = ok.to(torch.int8).argmax(-1)  # the first accepted proposal keeps the sampler exact
        w[rows[hit]] = cand[hit, first[hit]]
        todo[rows[hit]] = False
    return w


def _beta_half(n: int, dtype, generator: torch.Generator | None) -> torch.Tensor:
    """Beta(3/2, 3/2) samples: (1 + t) / 2, t the first coordinate of a uniform point on S^3
    (density ~ (1 - t^2)^(1/2)); drawn from normals so a torch.Generator makes it reproducible."""
    g = torch.randn(n, P, dtype=dtype, generator=generator)
    return (1 + g[:, 0] / g.norm(dim=-1)) / 2


def sample(mu: torch.Tensor, kappa: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """One exact sample per row: unit vectors [..., 4] from vMF(mu [..., 4], kappa [...])."""
    shape = mu.shape[:-1]
    mu = mu.reshape(-1, P)
    mu = mu / mu.norm(dim=-1, keepdim=True)
    kappa = kappa.reshape(-1).to(mu.dtype).clamp(min=MIN_KAPPA)
    w = _wood_w(kappa, generator)
    v = torch.randn(len(mu), P - 1, dtype=mu.dtype, generator=generator)
    v = v / v.norm(dim=-1, keepdim=True)
    x = torch.cat([w[:, None], (1 - w ** 2).clamp(min=0).sqrt()[:, None] * v], dim=-1)
    # Householder reflection H = I - 2 u u^T / u^T u with u = e1 - mu maps e1 to mu.
    u = -mu.clone()
    u[:, 0] += 1.0
    uu = (u * u).sum(-1, keepdim=True)
    at_pole = uu < 1e-12
    reflected = x - 2 * u * (x * u).sum(-1, keepdim=True) / torch.where(at_pole, torch.ones_like(uu), uu)
    return torch.where(at_pole, x, reflected).reshape(*shape, P)
