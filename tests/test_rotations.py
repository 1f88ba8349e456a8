"""The one rotations module: numpy (MuJoCo's helpers) and torch (closed form) give the same frames."""

import numpy as np
import torch

from tensorsyn import rotations as R


def _quats(n, seed=0):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def test_numpy_and_torch_agree():
    a, b, v = _quats(16, 0), _quats(16, 1), np.random.default_rng(2).normal(size=(16, 3))
    ta, tb, tv = (torch.as_tensor(x) for x in (a, b, v))
    np.testing.assert_allclose(R.quat_mul(a, b), R.quat_mul(ta, tb).numpy(), atol=1e-12)
    np.testing.assert_allclose(R.quat_conj(a), R.quat_conj(ta).numpy(), atol=1e-12)
    np.testing.assert_allclose(R.quat_rotate(a, v), R.quat_rotate(ta, tv).numpy(), atol=1e-12)
    np.testing.assert_allclose(R.quat_to_matrix(a), R.quat_to_matrix(ta).numpy(), atol=1e-12)
    axis, angle = v / np.linalg.norm(v, axis=-1, keepdims=True), np.linspace(-3, 3, 16)
    np.testing.assert_allclose(R.axis_angle_quat(axis, angle),
                               R.axis_angle_quat(torch.as_tensor(axis), torch.as_tensor(angle)).numpy(), atol=1e-12)
    np.testing.assert_allclose(R.canonical(a), R.canonical(ta).numpy(), atol=1e-12)


def test_matrix_round_trip_and_rotation_of_vectors():
    q = _quats(8, 3)
    m = R.quat_to_matrix(q)
    np.testing.assert_allclose(m @ m.transpose(0, 2, 1), np.broadcast_to(np.eye(3), (8, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(R.canonical(R.matrix_to_quat(m)), R.canonical(q), atol=1e-12)
    v = np.array([0.3, -1.0, 2.0])
    np.testing.assert_allclose(R.quat_rotate(q[0], v), m[0] @ v, atol=1e-12)
    # q * conj(q) is the identity
    np.testing.assert_allclose(R.quat_mul(q, R.quat_conj(q)), np.tile([1.0, 0, 0, 0], (8, 1)), atol=1e-12)


def test_difference_is_the_angle_between_orientations():
    q = _quats(1, 4)[0]
    dq = R.axis_angle_quat(np.array([0.0, 0.0, 1.0]), 0.3)
    assert np.isclose(np.linalg.norm(R.quat_difference(R.quat_mul(q, dq), q)), 0.3)
    np.testing.assert_allclose(R.rotvec_to_matrix(torch.tensor([0.0, 0.0, 0.3], dtype=torch.float64)).numpy(),
                               R.quat_to_matrix(dq), atol=1e-12)
    np.testing.assert_allclose(R.axis_angle_to_matrix(torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64),
                                                      torch.tensor(0.3, dtype=torch.float64)).numpy(),
                               R.quat_to_matrix(dq), atol=1e-12)


def test_quat_between_turns_a_onto_b():
    a = torch.nn.functional.normalize(torch.randn(10, 3, dtype=torch.float64), dim=-1)
    b = torch.nn.functional.normalize(torch.randn(10, 3, dtype=torch.float64), dim=-1)
    torch.testing.assert_close(R.quat_rotate(R.quat_between(a, b), a), b)
