"""Synergy metrics: reconstruction error and thesis 3.1.1 smoothness, against hand-computed values."""

import itertools
import math
from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from tensorsyn.synergy import AE, CVAE, PCA, grid_smoothness, latent_grid, reconstruction_error, smoothness
from tensorsyn.synergy.synthetic import synthetic_grasps

CONF = Path(__file__).resolve().parents[1] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def plane():
    """Postures on a 2-D plane of joint space: PCA's decoder is then an exact isometry up to its scale."""
    g = torch.Generator().manual_seed(0)
    basis = torch.linalg.qr(torch.randn(HAND.n_joints, 2, generator=g))[0]
    u = torch.rand(200, 2, generator=g) * torch.tensor([0.8, 0.3])
    return TensorDict(posture=u @ basis.T + 0.4, batch_size=[200])


def reference_smoothness(decode, low, high, n):
    """Thesis 3.1.1 written out vertex by vertex: s_i = mean distance to the neighbours it has."""
    axes = [torch.linspace(float(lo), float(hi), n) for lo, hi in zip(low, high)]
    s = []
    for i, j in itertools.product(range(n), repeat=2):
        here = decode(torch.stack([axes[0][i], axes[1][j]]))
        d = [
            torch.rad2deg(decode(torch.stack([axes[0][a], axes[1][b]])) - here).norm()
            for a, b in itertools.product(range(i - 1, i + 2), range(j - 1, j + 2))
            if (a, b) != (i, j) and 0 <= a < n and 0 <= b < n
        ]
        s.append(torch.stack(d).mean())
    s = torch.stack(s)
    return float(s.mean()), float(s.std(correction=0))


def test_reconstruction_error_is_mean_squared_euclidean_error_in_degrees():
    # joint 0 varies by +-2 degrees, joint 1 by +-1 degree in an orthogonal pattern: a 1-D PCA keeps
    # joint 0 and leaves every grasp exactly 1 degree off on joint 1
    posture = torch.full((4, HAND.n_joints), 0.3)
    posture[:, 0] += torch.deg2rad(torch.tensor([2.0, 2.0, -2.0, -2.0]))
    posture[:, 1] += torch.deg2rad(torch.tensor([1.0, -1.0, 1.0, -1.0]))
    td = TensorDict(posture=posture, batch_size=[4])
    error = reconstruction_error(PCA(HAND, 1).fit(td, seed=0), td)
    assert error.mse == pytest.approx(1.0, rel=1e-4)
    assert error.joint_rmse == pytest.approx(math.sqrt(1.0 / HAND.n_joints), rel=1e-4)
    assert reconstruction_error(PCA(HAND, 2).fit(td, seed=0), td).mse == pytest.approx(0.0, abs=1e-6)


def test_smoothness_of_a_linear_decoder_by_hand_including_edges(plane):
    model = PCA(HAND, 2).fit(plane, seed=0)
    loc = model.encode(plane["posture"])[0]
    hx, hy = ((loc.max(0).values - loc.min(0).values) / 2).tolist()  # 3 x 3 grid spacing
    scale = math.degrees(float(model.posture_std[0]))  # decode = mean + std * W z, W orthonormal
    ax, ay, diag = scale * hx, scale * hy, scale * math.hypot(hx, hy)
    corner = (ax + ay + diag) / 3
    edge_x = (2 * ax + ay + 2 * diag) / 5  # middle of a side running along x
    edge_y = (ax + 2 * ay + 2 * diag) / 5
    centre = (2 * ax + 2 * ay + 4 * diag) / 8
    s = torch.tensor([corner] * 4 + [edge_x] * 2 + [edge_y] * 2 + [centre], dtype=torch.float64)
    result = smoothness(model, plane, 3)
    assert result.mean == pytest.approx(float(s.mean()), rel=1e-4)
    assert result.std == pytest.approx(float(s.std(correction=0)), rel=1e-3)
    assert (result.grid_size, result.n_conditions) == (3, 1)


def test_smoothness_of_a_nonlinear_decoder_matches_the_vertex_by_vertex_definition():
    td = synthetic_grasps(HAND, 150)
    model = AE(HAND, 2, epochs=20).fit(td, seed=0, progress=False)
    with torch.no_grad():
        result = smoothness(model, td, 4)
        reference = reference_smoothness(model.decode, model.latent_low, model.latent_high, 4)
    assert (result.mean, result.std) == pytest.approx(reference, rel=1e-4)
    assert smoothness(model, None, 4) == result  # without data: the training set's latent box


def test_conditioned_smoothness_averages_over_distinct_conditions():
    td = synthetic_grasps(HAND, 150)
    model = CVAE(HAND, 2, epochs=20).fit(td, seed=0, progress=False)
    subset = td[td["object_shape"][:, 0] == 1]  # spheres only: three distinct conditions (sizes)
    conditions = torch.unique(model.condition_of(subset), dim=0)
    assert len(conditions) == 3
    with torch.no_grad():
        loc = model.encode(subset["posture"], model.condition_of(subset))[0]
        per_condition = [
            reference_smoothness(lambda z, c=c: model.decode(z, c), loc.min(0).values, loc.max(0).values, 4)
            for c in conditions
        ]
    result = smoothness(model, subset, 4)
    assert result.n_conditions == 3
    assert result.mean == pytest.approx(sum(m for m, _ in per_condition) / 3, rel=1e-4)
    assert result.std == pytest.approx(sum(s for _, s in per_condition) / 3, rel=1e-4)


def test_grid_smoothness_counts_neighbours_in_any_dimension():
    # postures = the vertex index along a 1-D grid: every neighbour is 1 away, ends have one neighbour
    line = torch.arange(5.0)[:, None]
    assert grid_smoothness(line, 1)[0] == pytest.approx(1.0)
    # 3-D grid of postures equal to their coordinates: distances 1, sqrt 2, sqrt 3; the centre has 26
    cube = latent_grid(torch.zeros(3), torch.full((3,), 2.0), 3)
    mean, _ = grid_smoothness(cube[None], 3)
    centre = (6 * 1 + 12 * math.sqrt(2) + 8 * math.sqrt(3)) / 26
    corner = (3 * 1 + 3 * math.sqrt(2) + 1 * math.sqrt(3)) / 7
    edge = (4 * 1 + 5 * math.sqrt(2) + 2 * math.sqrt(3)) / 11
    face = (5 * 1 + 8 * math.sqrt(2) + 4 * math.sqrt(3)) / 17
    assert float(mean[0]) == pytest.approx((centre + 8 * corner + 12 * edge + 6 * face) / 27, rel=1e-5)


def test_smoothness_rejects_degenerate_grids(plane):
    model = PCA(HAND, 2).fit(plane, seed=0)
    with pytest.raises(ValueError, match="at least 2 points"):
        smoothness(model, plane, 1)
    with pytest.raises(ValueError, match="too large"):
        smoothness(PCA(HAND, 8).fit(plane, seed=0), plane, 25)


@pytest.mark.parametrize("kind", ["fixed", "coupled", "independent"])
def test_metrics_count_a_dependent_joint_only_over_all_joints(plane, kind):
    """A decoder that moves one joint with the latent point: over ``independent`` joints the metrics
    see it only when that joint is independent; over ``all`` always."""
    from tensorsyn.synergy.metrics import metric_joints

    joint = {"fixed": "robot0:WRJ1", "coupled": "robot0:FFJ0", "independent": "robot0:FFJ1"}[kind]
    index = HAND.joint_index(joint)
    assert (index in metric_joints(HAND)) == (kind == "independent") and metric_joints(HAND, "all") == list(range(24))

    class Moved(PCA):
        def decode(self, z, condition=None):
            out = super().decode(z, condition).clone()
            out[..., index] += 0.5 * z[..., 0]  # a bend the grasps do not have
            return out

    plain, moved = PCA(HAND, 2).fit(plane, seed=0), Moved(HAND, 2).fit(plane, seed=0)
    for which in ("independent", "all"):
        joints = metric_joints(HAND, which)
        changed = which == "all" or kind == "independent"
        for metric in (lambda m: reconstruction_error(m, plane, joints).mse, lambda m: smoothness(m, plane, 5, joints).mean):
            assert (abs(metric(moved) - metric(plain)) > 1e-3) == changed, (which, kind)
    with pytest.raises(ValueError, match="evaluation.joints='some'"):
        metric_joints(HAND, "some")
