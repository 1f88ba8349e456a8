"""von Mises-Fisher on S^3: exact samples match known moments, the density is normalised, no NaN at e1."""

import math

import pytest
import torch

from tensorsyn.sampling import vmf


@pytest.mark.parametrize("kappa", [0.3, 4.0, 60.0])
def test_mean_resultant_and_isotropic_tangent(kappa):
    mu = torch.tensor([0.3, -0.5, 0.7, 0.4], dtype=torch.float64)
    mu = mu / mu.norm()
    n = 40000
    x = vmf.sample(mu.expand(n, 4), torch.full((n,), kappa, dtype=torch.float64), torch.Generator().manual_seed(1))
    assert torch.allclose(x.norm(dim=-1), torch.ones(n, dtype=torch.float64), atol=1e-9)
    w = x @ mu
    expected = float(vmf.mean_resultant(torch.tensor(kappa, dtype=torch.float64)))
    assert abs(float(w.mean()) - expected) < 4 * float(w.std()) / math.sqrt(n)
    # E[x] = A(kappa) mu: the part orthogonal to mu averages out.
    orth = x - w[:, None] * mu
    assert float(orth.mean(0).norm()) < 0.02


def test_mean_resultant_limits():
    k = torch.tensor([1e-3, 1e3], dtype=torch.float64)
    a = vmf.mean_resultant(k)
    assert abs(float(a[0]) - 1e-3 / 4) < 1e-6  # A_p(k) ~ k / p near 0
    assert abs(float(a[1]) - (1 - 1.5 / 1e3)) < 1e-5  # ~ 1 - (p - 1) / (2k) for large k


def test_log_prob_integrates_to_one():
    g = torch.Generator().manual_seed(0)
    u = torch.randn(400000, 4, dtype=torch.float64, generator=g)
    u = u / u.norm(dim=-1, keepdim=True)
    mu = torch.tensor([0.5, 0.5, 0.5, 0.5], dtype=torch.float64)
    for antipodal in (False, True):
        p = vmf.log_prob(u, mu, torch.tensor(3.0, dtype=torch.float64), antipodal=antipodal).exp()
        assert abs(float(p.mean()) * 2 * math.pi ** 2 - 1) < 0.02  # area of S^3 is 2 pi^2


def test_identity_mean_is_not_nan_and_antipodes_share_density():
    mu = torch.tensor([[1.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0]])
    x = vmf.sample(mu.repeat(500, 1), torch.full((1000,), 20.0), torch.Generator().manual_seed(0))
    assert torch.isfinite(x).all()
    assert (x[0::2, 0] > 0.5).float().mean() > 0.95 and (x[1::2, 0] < -0.5).float().mean() > 0.95
    q = torch.tensor([0.6, 0.0, 0.8, 0.0])
    assert torch.allclose(vmf.log_prob(q, mu[0], torch.tensor(5.0)), vmf.log_prob(-q, mu[0], torch.tensor(5.0)))
    assert vmf.log_prob(q, mu[0], torch.tensor(5.0), antipodal=False) > vmf.log_prob(-q, mu[0], torch.tensor(5.0), antipodal=False)


def test_large_kappa_is_stable():
    mu = torch.randn(256, 4)
    x = vmf.sample(mu, torch.full((256,), 1e6))
    assert torch.isfinite(x).all()
    assert float(((x * mu / mu.norm(dim=-1, keepdim=True)).sum(-1)).min()) > 0.999
