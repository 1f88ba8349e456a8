"""Batched, differentiable forward kinematics of a configured hand, in torch.

Built once from the compiled MuJoCo model's kinematic tree (body offsets, hinge axes), so it agrees
with ``mj_kinematics`` to float precision (tested to 1e-6 m) while running on whole batches of
postures and giving gradients for the grasp synthesizer's inverse kinematics.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch
from torch import nn

from tensorsyn.hands.mjcf import hand_model
from tensorsyn.hands.spec import HandSpec
from tensorsyn.rotations import axis_angle_to_matrix, quat_to_matrix


class HandKinematics(nn.Module):
    """Forward kinematics: ``posture`` [..., n_joints] -> body frames, sites and contact points.

    Poses are expressed in the hand config's ``frame_body`` frame (the "hand frame").
    """

    def __init__(self, hand: HandSpec, dtype: torch.dtype = torch.float64):
        super().__init__()
        self.hand = hand
        model = hand_model(hand)
        self._model = model
        self.nbody = model.nbody
        self.parent = [int(p) for p in model.body_parentid]
        if any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in range(model.njnt)):
            raise ValueError(f"hand {hand.name!r}: only hinge joints are supported by HandKinematics")
        # Index into the posture vector for each MuJoCo joint.
        posture_of_joint = {}
        for i, name in enumerate(hand.joints):
            posture_of_joint[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)] = i
        if len(posture_of_joint) != model.njnt:
            raise ValueError(f"hand {hand.name!r}: `joints` must list all {model.njnt} joints of the MJCF")
        self.body_joints = [
            [(posture_of_joint[j], j) for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])]
            for b in range(model.nbody)
        ]
        self.register_buffer("body_pos", torch.as_tensor(model.body_pos, dtype=dtype))
        self.register_buffer("body_rot", quat_to_matrix(torch.as_tensor(model.body_quat, dtype=dtype)))
        self.register_buffer("jnt_axis", torch.as_tensor(model.jnt_axis, dtype=dtype))
        self.register_buffer("jnt_pos", torch.as_tensor(model.jnt_pos, dtype=dtype))
        self.frame_id = self.body_id(hand.frame_body)
        points = hand.contact_points
        self.point_names = list(points)
        self.point_body = [self.body_id(p.body) for p in points.values()]
        self.register_buffer("point_pos", torch.tensor([p.pos for p in points.values()], dtype=dtype))
        normals = torch.tensor([p.normal for p in points.values()], dtype=dtype)
        self.register_buffer("point_normal", normals / normals.norm(dim=-1, keepdim=True))

    def body_id(self, name: str) -> int:
        i = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, name)
        if i < 0:
            raise KeyError(f"hand {self.hand.name!r}: no body {name!r}")
        return i

    def site_id(self, name: str) -> int:
        i = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_SITE, name)
        if i < 0:
            raise KeyError(f"hand {self.hand.name!r}: no site {name!r}")
        return i

    def body_frames(self, posture: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World-to-body rotations [..., nbody, 3, 3] and positions [..., nbody, 3] in the hand frame."""
        posture = posture.to(self.body_pos.dtype)
        batch = posture.shape[:-1]
        eye = torch.eye(3, dtype=posture.dtype).expand(batch + (3, 3))
        rots, poss = [eye], [torch.zeros(batch + (3,), dtype=posture.dtype)]
        for b in range(1, self.nbody):
            pr, pp = rots[self.parent[b]], poss[self.parent[b]]
            r = pr @ self.body_rot[b]
            p = pp + (pr @ self.body_pos[b].unsqueeze(-1)).squeeze(-1)
            for qi, j in self.body_joints[b]:
                anchor = p + (r @ self.jnt_pos[j].unsqueeze(-1)).squeeze(-1)
                r = r @ axis_angle_to_matrix(self.jnt_axis[j], posture[..., qi])
                p = anchor - (r @ self.jnt_pos[j].unsqueeze(-1)).squeeze(-1)
            rots.append(r)
            poss.append(p)
        rot, pos = torch.stack(rots, -3), torch.stack(poss, -2)
        if self.frame_id != 0:
            fr, fp = rot[..., self.frame_id, :, :], pos[..., self.frame_id, :]
            rot = fr.transpose(-1, -2).unsqueeze(-3) @ rot
            pos = ((pos - fp.unsqueeze(-2)).unsqueeze(-2) @ fr.unsqueeze(-3)).squeeze(-2)
        return rot, pos

    def sites(self, posture: torch.Tensor, names: list[str]) -> torch.Tensor:
        """Positions [..., len(names), 3] of MJCF sites in the hand frame."""
        rot, pos = self.body_frames(posture)
        ids = [self.site_id(n) for n in names]
        bodies = [int(self._model.site_bodyid[i]) for i in ids]
        local = torch.as_tensor(np.asarray(self._model.site_pos[ids]), dtype=pos.dtype)
        return pos[..., bodies, :] + (rot[..., bodies, :, :] @ local.unsqueeze(-1)).squeeze(-1)

    def fingertips(self, posture: torch.Tensor) -> torch.Tensor:
        """Fingertip site positions [..., n_tips, 3] in the order of ``hand.fingertips``."""
        return self.sites(posture, list(self.hand.fingertips.values()))

    def grasp_size(self, posture: torch.Tensor) -> torch.Tensor:
        """Thumb-tip to index-tip distance [...] (metres): the thesis' grasp size."""
        a, b = self.hand.grasp_size_tips
        tips = self.sites(posture, [self.hand.fingertips[a], self.hand.fingertips[b]])
        return (tips[..., 0, :] - tips[..., 1, :]).norm(dim=-1)

    def points(self, posture: torch.Tensor, names: list[str] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Contact point positions and outward normals [..., n_points, 3] in the hand frame."""
        return self.points_from_frames(*self.body_frames(posture), names)

    def points_from_frames(self, rot: torch.Tensor, pos: torch.Tensor, names: list[str] | None = None):
        """:meth:`points` from precomputed :meth:`body_frames` (saves a forward pass)."""
        idx = list(range(len(self.point_names))) if names is None else [self.point_names.index(n) for n in names]
        bodies = [self.point_body[i] for i in idx]
        r = rot[..., bodies, :, :]
        p = pos[..., bodies, :] + (r @ self.point_pos[idx].unsqueeze(-1)).squeeze(-1)
        n = (r @ self.point_normal[idx].unsqueeze(-1)).squeeze(-1)
        return p, n
