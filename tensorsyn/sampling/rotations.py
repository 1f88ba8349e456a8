"""Batched unit-quaternion helpers (w, x, y, z) for placing objects and moving grasps between frames."""

from __future__ import annotations

import torch


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a * b, [..., 4]."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz,
                        aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx,
                        aw * bz + ax * by - ay * bx + az * bw], dim=-1)


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    return q * torch.tensor([1.0, -1.0, -1.0, -1.0], dtype=q.dtype)


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v [..., 3] by unit quaternions q [..., 4]."""
    qv = torch.cat([torch.zeros_like(v[..., :1]), v], dim=-1)
    return quat_mul(quat_mul(q, qv), quat_conj(q))[..., 1:]


def axis_angle_quat(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Quaternions [..., 4] for rotations by ``angle`` [...] about unit ``axis`` [..., 3]."""
    half = angle[..., None] / 2
    return torch.cat([half.cos(), half.sin() * axis], dim=-1)


def quat_between(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """The shortest-arc rotation taking unit vectors a onto b (needs a . b > -1)."""
    q = torch.cat([1 + (a * b).sum(-1, keepdim=True), torch.linalg.cross(a, b, dim=-1)], dim=-1)
    return q / q.norm(dim=-1, keepdim=True)


def canonical(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternions on the w >= 0 hemisphere (q and -q are the same rotation)."""
    q = q / q.norm(dim=-1, keepdim=True)
    return torch.where(q[..., :1] < 0, -q, q)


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
