"""Quaternions and rotation matrices, one implementation for the whole project.

Convention: unit quaternions in MuJoCo's (w, x, y, z) order; ``quat_rotate(q, v)`` maps a vector
from the rotated frame to the reference frame (MuJoCo's ``mju_rotVecQuat``).

Every function takes numpy arrays (or sequences) or torch tensors and returns the same kind.
Numpy inputs go through MuJoCo's own ``mju_*`` helpers, so composer tasks and the batched physics
checks compute frames bit for bit as MuJoCo does; torch inputs use the closed-form expressions,
batched over leading dimensions and differentiable (forward kinematics, grasp IK, samplers).

This module imports nothing from the project: it sits below every subpackage (hands, sim, data),
which is why it is a top-level module and not part of ``tensorsyn.sim``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch


def _np(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _each(fn, out_shape, *arrays) -> np.ndarray:
    """Apply a single-element MuJoCo helper over the leading (batch) dimensions of ``arrays``."""
    arrays = [_np(a) for a in arrays]
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    arrays = [np.broadcast_to(a, lead + a.shape[-1:]) for a in arrays]
    out = np.empty(lead + out_shape)
    for i in np.ndindex(*lead):
        fn(out[i], *(np.ascontiguousarray(a[i]) for a in arrays))
    return out


def quat_mul(a, b):
    """Hamilton product ``a * b`` [..., 4] (rotate by ``b``, then by ``a``)."""
    if isinstance(a, torch.Tensor):
        aw, ax, ay, az = a.unbind(-1)
        bw, bx, by, bz = b.unbind(-1)
        return torch.stack([aw * bw - ax * bx - ay * by - az * bz,
                            aw * bx + ax * bw + ay * bz - az * by,
                            aw * by - ax * bz + ay * bw + az * bx,
                            aw * bz + ax * by - ay * bx + az * bw], dim=-1)
    return _each(mujoco.mju_mulQuat, (4,), a, b)


def quat_conj(q):
    """Conjugate [..., 4]: the inverse rotation of a unit quaternion."""
    if isinstance(q, torch.Tensor):
        return q * torch.tensor([1.0, -1.0, -1.0, -1.0], dtype=q.dtype, device=q.device)
    return _each(mujoco.mju_negQuat, (4,), q)


def quat_rotate(q, v):
    """Rotate vectors ``v`` [..., 3] by unit quaternions ``q`` [..., 4]."""
    if isinstance(q, torch.Tensor):
        qv = torch.cat([torch.zeros_like(v[..., :1]), v], dim=-1)
        return quat_mul(quat_mul(q, qv), quat_conj(q))[..., 1:]
    return _each(lambda out, vv, qq: mujoco.mju_rotVecQuat(out, vv, qq), (3,), v, q)


def quat_to_matrix(q):
    """Rotation matrices [..., 3, 3] of quaternions [..., 4] (normalised first)."""
    if isinstance(q, torch.Tensor):
        q = q / q.norm(dim=-1, keepdim=True)
        w, x, y, z = q.unbind(-1)
        return torch.stack([
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ], dim=-1).reshape(q.shape[:-1] + (3, 3))
    q = _np(q)
    return _each(mujoco.mju_quat2Mat, (9,), q / np.linalg.norm(q, axis=-1, keepdims=True)).reshape(q.shape[:-1] + (3, 3))


def quat_difference(a, b) -> np.ndarray:
    """Rotation vectors [..., 3] (numpy, in the frame of ``b``) taking ``b`` to ``a`` (``mju_subQuat``);
    its norm is the angle between the two orientations."""
    return _each(mujoco.mju_subQuat, (3,), a, b)


def matrix_to_quat(m) -> np.ndarray:
    """Quaternions [..., 4] of rotation matrices [..., 3, 3] (numpy; MuJoCo's ``mju_mat2Quat``).
    The sign is MuJoCo's; use :func:`canonical` for the w >= 0 representative."""
    m = _np(m)
    return _each(mujoco.mju_mat2Quat, (4,), m.reshape(m.shape[:-2] + (9,)))


def axis_angle_quat(axis, angle):
    """Quaternions [..., 4] for rotations by ``angle`` [...] (rad) about unit ``axis`` [..., 3]."""
    if isinstance(axis, torch.Tensor):
        half = torch.as_tensor(angle, dtype=axis.dtype)[..., None] / 2
        return torch.cat([half.cos(), half.sin() * axis], dim=-1)
    angle = _np(angle)
    return _each(lambda out, ax, an: mujoco.mju_axisAngle2Quat(out, ax, float(an[0])), (4,), axis, angle[..., None])


def axis_angle_to_matrix(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rodrigues' formula (torch): rotation by ``angle`` [...] about the unit ``axis`` [3]."""
    kx, ky, kz = axis.unbind(-1)
    zero = torch.zeros_like(kx)
    k = torch.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero]).reshape(3, 3)
    s, c = torch.sin(angle)[..., None, None], torch.cos(angle)[..., None, None]
    return torch.eye(3, dtype=angle.dtype) + s * k + (1 - c) * (k @ k)


def rotvec_to_matrix(omega: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [..., 3, 3] from rotation vectors [..., 3] (axis * angle), batched Rodrigues (torch)."""
    angle = omega.norm(dim=-1, keepdim=True)
    k = omega / angle.clamp(min=1e-12)
    kx, ky, kz = k.unbind(-1)
    zero = torch.zeros_like(kx)
    K = torch.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], dim=-1).reshape(omega.shape[:-1] + (3, 3))
    s, c = torch.sin(angle)[..., None], torch.cos(angle)[..., None]
    return torch.eye(3, dtype=omega.dtype) + s * K + (1 - c) * (K @ K)


def quat_between(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """The shortest-arc rotation (torch) taking unit vectors ``a`` onto ``b`` (needs a . b > -1)."""
    q = torch.cat([1 + (a * b).sum(-1, keepdim=True), torch.linalg.cross(a, b, dim=-1)], dim=-1)
    return q / q.norm(dim=-1, keepdim=True)


def canonical(q):
    """The w >= 0 representative of each quaternion (q and -q are the same rotation); torch inputs
    are normalised too."""
    if isinstance(q, torch.Tensor):
        q = q / q.norm(dim=-1, keepdim=True)
        return torch.where(q[..., :1] < 0, -q, q)
    q = _np(q)
    return q * np.where(q[..., :1] < 0, -1.0, 1.0)


def hand_pose_in_world(position: torch.Tensor, rotation: torch.Tensor, object_position: torch.Tensor,
                       object_rotation: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """World pose of the hand that grasps an object at a world pose (thesis 5.2.2).

    ``position``/``rotation`` are a sampled grasp: the object's pose in the hand frame. The hand's
    pose in the object frame is its inverse; composing with the object's world pose keeps the
    hand-object transform fixed. Returns (hand position [..., 3], hand rotation [..., 4]).
    """
    inv = quat_conj(rotation)
    hand_in_object = -quat_rotate(inv, position)
    return (object_position + quat_rotate(object_rotation, hand_in_object),
            canonical(quat_mul(object_rotation, inv)))
