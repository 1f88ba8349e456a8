"""Regrasp trajectories: latent interpolation (thesis 3.1.4), condition offsets, the joint baseline."""

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from tensorsyn.synergy import AE, CVAE, PCA, TRAJECTORY, RegraspTrajectory, interpolate, joint_interpolation
from tensorsyn.synergy.synthetic import synthetic_grasps

CONF = Path(__file__).resolve().parents[1] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def data():
    return synthetic_grasps(HAND, 150)


@pytest.fixture(scope="module")
def cvae(data):
    return CVAE(HAND, 2, epochs=10).fit(data, seed=0, progress=False)


def pairs(data, n):
    return TensorDict(start=data[:n], goal=data[n : 2 * n], batch_size=[n])


def test_joint_interpolation_is_linear_and_inclusive(data):
    start, goal = data["posture"][0], data["posture"][1]
    trajectory = joint_interpolation(start, goal)
    assert trajectory.shape == (10, HAND.n_joints)
    assert torch.equal(trajectory[0], start) and torch.allclose(trajectory[-1], goal)
    steps = trajectory.diff(dim=0)
    assert torch.allclose(steps, (goal - start).expand_as(steps) / 9, atol=1e-6)


def test_full_rank_pca_trajectory_is_the_joint_trajectory(data):
    """PCA at full latent dimension is a rotation: interpolating its latents interpolates joints."""
    model = PCA(HAND, HAND.n_joints).fit(data, seed=0)
    start, goal = data["posture"][:3], data["posture"][3:6]
    assert torch.allclose(interpolate(model, start, goal), joint_interpolation(start, goal), atol=1e-5)


def test_latent_trajectory_decodes_evenly_spaced_latents_between_the_encodings(data):
    model = AE(HAND, 2, epochs=10).fit(data, seed=0, progress=False)
    start, goal = data["posture"][0], data["posture"][1]
    trajectory = interpolate(model, start, goal, steps=7, anchor="none")
    z0, z1 = model.encode(start)[0], model.encode(goal)[0]
    expected = model.decode(torch.stack([z0 + t * (z1 - z0) for t in torch.linspace(0, 1, 7)]))
    assert trajectory.shape == (7, HAND.n_joints)
    assert torch.allclose(trajectory, expected, atol=1e-6)


@pytest.mark.parametrize("name", ["ae", "cvae"])
def test_anchored_trajectory_starts_at_the_held_grasp(name, cvae, data):
    """``start``: the first waypoint is the start posture itself (no jump of the reconstruction
    error away from the grasp the hand holds), the last the model's decoding of the goal; ``both``
    also ends at the goal. Every step is the decoded path's step plus the same share of the residuals."""
    model = cvae if name == "cvae" else AE(HAND, 2, epochs=10).fit(data, seed=0, progress=False)
    c = model.condition_of(data) if model.conditioned else None
    start, goal = data["posture"][:3], data["posture"][3:6]
    args = (c[:3], c[:3]) if c is not None else ()  # one condition per pair (one object, as in the regrasp)
    start_only, both = (interpolate(model, start, goal, *args, anchor=a) for a in ("start", "both"))
    decoded = interpolate(model, start, goal, *args)  # the default: thesis 3.1.4's D(z)
    for anchored in (start_only, both):
        torch.testing.assert_close(anchored[:, 0], start, atol=1e-5, rtol=0)
        extra = anchored.diff(dim=1) - decoded.diff(dim=1)
        torch.testing.assert_close(extra, extra[:, :1].expand_as(extra), atol=1e-5, rtol=0)
    assert (decoded[:, 0] - start).norm(dim=-1).min() > 1e-3  # the decoded start is a jump away
    torch.testing.assert_close(start_only[:, -1], decoded[:, -1], atol=1e-5, rtol=0)
    torch.testing.assert_close(both[:, -1], goal, atol=1e-5, rtol=0)
    module = RegraspTrajectory(model, anchor="start")(pairs(data, 3))[TRAJECTORY]
    torch.testing.assert_close(module[:, 0], start, atol=1e-5, rtol=0)
    with pytest.raises(ValueError, match="regrasp.anchor"):
        RegraspTrajectory(model, anchor="goal")


def test_both_ends_anchored_pca_is_joint_interpolation(data):
    model = PCA(HAND, 2).fit(data, seed=0)
    start, goal = data["posture"][:3], data["posture"][3:6]
    torch.testing.assert_close(interpolate(model, start, goal, anchor="both"), joint_interpolation(start, goal),
                               atol=1e-5, rtol=0)


def test_batched_pairs_match_single_pairs(cvae, data):
    c = cvae.condition_of(data)
    batched = interpolate(cvae, data["posture"][:4], data["posture"][4:8], c[:4], c[4:8])
    assert batched.shape == (4, 10, HAND.n_joints)
    for i in range(4):
        single = interpolate(cvae, data["posture"][i], data["posture"][4 + i], c[i], c[4 + i])
        assert torch.allclose(batched[i], single, atol=1e-6)


def test_cvae_trajectory_encodes_each_end_with_its_condition_and_decodes_with_the_starts(cvae, data):
    c = cvae.condition_of(data)
    start, goal = data["posture"][0], data["posture"][1]
    trajectory = interpolate(cvae, start, goal, c[0], c[1], anchor="none")
    z_goal = cvae.encode(goal, c[1])[0]
    assert torch.allclose(trajectory[-1], cvae.decode(z_goal, c[0]), atol=1e-6)
    assert torch.allclose(trajectory[0], cvae.decode(cvae.encode(start, c[0])[0], c[0]), atol=1e-6)


def test_module_applies_condition_offset_to_the_decode_condition_only(cvae, data):
    td = pairs(data, 5)
    firm = RegraspTrajectory(cvae, condition_offset={"object_size": -0.5})(td.clone())[TRAJECTORY]
    plain = RegraspTrajectory(cvae)(td.clone())[TRAJECTORY]
    c_start, c_goal = cvae.condition_of(td["start"]), cvae.condition_of(td["goal"])
    lowered = c_start.clone()
    lowered[:, cvae.condition_slices["object_size"]] -= 0.5
    expected = interpolate(cvae, td["start", "posture"], td["goal", "posture"], c_start, c_goal, condition=lowered)
    assert firm.shape == (5, 10, HAND.n_joints)
    assert torch.allclose(firm, expected, atol=1e-6)
    assert torch.allclose(plain, interpolate(cvae, td["start", "posture"], td["goal", "posture"], c_start, c_goal))
    assert not torch.allclose(firm, plain)


def test_anchored_residuals_are_decoded_with_each_ends_own_condition(cvae, data):
    """Under a decode-condition offset the path no longer passes through D(E(start), c_start): the
    anchors still remove each end's own reconstruction residual (the path's ends are reused only
    when they were decoded with that end's condition)."""
    td = pairs(data, 4)
    (q0, q1), (c0, c1) = (td[e, "posture"] for e in ("start", "goal")), (cvae.condition_of(td[e]) for e in ("start", "goal"))
    lowered = c0.clone()
    lowered[:, cvae.condition_slices["object_size"]] -= 0.5
    z0, z1 = cvae.encode(q0, c0)[0], cvae.encode(q1, c1)[0]
    for condition in (None, lowered):
        path = interpolate(cvae, q0, q1, c0, c1, condition=condition)
        start_only = interpolate(cvae, q0, q1, c0, c1, condition=condition, anchor="start")
        both = interpolate(cvae, q0, q1, c0, c1, condition=condition, anchor="both")
        w = torch.linspace(0, 1, 10)[:, None]
        r0, r1 = (q0 - cvae.decode(z0, c0))[:, None], (q1 - cvae.decode(z1, c1))[:, None]
        torch.testing.assert_close(start_only, path + (1 - w) * r0, atol=1e-5, rtol=0)
        torch.testing.assert_close(both, path + (1 - w) * r0 + w * r1, atol=1e-5, rtol=0)


def test_module_keys_and_joint_baseline(cvae, data):
    module = RegraspTrajectory(cvae)
    assert module.in_keys == [("start", "posture"), ("start", "object_shape"), ("start", "object_size"),
                              ("goal", "posture"), ("goal", "object_shape"), ("goal", "object_size")]
    assert module.out_keys == [TRAJECTORY]
    baseline = RegraspTrajectory(None, steps=4)
    assert baseline.in_keys == [("start", "posture"), ("goal", "posture")]
    td = pairs(data, 3)
    out = baseline(td.clone())[TRAJECTORY]
    assert torch.equal(out, joint_interpolation(td["start", "posture"], td["goal", "posture"], 4))


def test_bad_condition_offsets(cvae, data):
    with pytest.raises(ValueError, match="needs a conditioned model"):
        RegraspTrajectory(None, condition_offset={"object_size": -0.5})
    with pytest.raises(ValueError, match=r"condition offsets \['grasp_size'\] are not condition keys"):
        RegraspTrajectory(cvae, condition_offset={"grasp_size": -0.01})
    with pytest.raises(ValueError, match="pass a condition"):
        interpolate(cvae, data["posture"][0], data["posture"][1])
