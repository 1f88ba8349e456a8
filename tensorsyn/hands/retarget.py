"""Human hand keypoints -> robot joint angles by a fixed angle mapping (thesis 6.1.1), batched.

For each mapped robot joint, the angle between two bones of the human hand (each bone a pair of
keypoints) is remapped linearly from its human range onto the joint's range and clipped to the
joint's limits. The table is configuration (``conf/retarget/<hand>.yaml``), so another hand or
keypoint layout is a new file, not code.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import torch
from torch import nn

from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.hands.spec import HandSpec


def bone_angle(keypoints: torch.Tensor, u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Angles [..., m] in [0, pi] between bones ``u`` [m, 2] and ``v`` [m, 2] of ``keypoints`` [..., K, 3]."""
    a = keypoints[..., u[:, 1], :] - keypoints[..., u[:, 0], :]
    b = keypoints[..., v[:, 1], :] - keypoints[..., v[:, 0], :]
    return torch.atan2(torch.linalg.cross(a, b).norm(dim=-1), (a * b).sum(-1))


class Retargeter(nn.Module):
    """``keypoints`` [..., K, 3] -> ``posture`` [..., n_joints] of ``hand`` (radians, hand joint order)."""

    def __init__(self, hand: HandSpec, mappings: Sequence[Mapping], n_keypoints: int = 21):
        super().__init__()
        self.hand = hand
        limits = joint_limits(hand).double()
        index, u, v, human, robot = [], [], [], [], []
        for i, m in enumerate(mappings):
            where = f"retarget mapping {i} ({dict(m).get('joint')!r})"
            try:
                j = hand.joint_index(m["joint"])
            except KeyError as e:
                raise ValueError(f"{where}: {e}") from None
            bones = [list(m["u"]), list(m["v"])]
            if any(len(b) != 2 or not all(0 <= k < n_keypoints for k in b) for b in bones):
                raise ValueError(f"{where}: u and v must be keypoint pairs in [0, {n_keypoints}), got {bones}")
            lo, hi = (float(x) for x in m["human"])
            if not hi > lo:
                raise ValueError(f"{where}: human range {m['human']} must be increasing")
            index.append(j)
            u.append(bones[0])
            v.append(bones[1])
            human.append([lo, hi])
            robot.append([float(x) for x in m.get("robot", limits[j].tolist())])
        if len(set(index)) != len(index):
            raise ValueError("retarget mappings name a joint twice")
        self.n_keypoints = n_keypoints
        self.register_buffer("index", torch.tensor(index, dtype=torch.long))
        self.register_buffer("u", torch.tensor(u, dtype=torch.long).reshape(-1, 2))
        self.register_buffer("v", torch.tensor(v, dtype=torch.long).reshape(-1, 2))
        self.register_buffer("human", torch.tensor(human, dtype=torch.float64).reshape(-1, 2))
        self.register_buffer("robot", torch.tensor(robot, dtype=torch.float64).reshape(-1, 2))
        self.register_buffer("limits", limits)

    def forward(self, keypoints: torch.Tensor) -> torch.Tensor:
        if keypoints.shape[-2:] != (self.n_keypoints, 3):
            raise ValueError(f"keypoints must be [..., {self.n_keypoints}, 3], got {list(keypoints.shape)}")
        kp = keypoints.to(torch.float64)
        theta = bone_angle(kp, self.u, self.v)
        t = ((theta - self.human[:, 0]) / (self.human[:, 1] - self.human[:, 0])).clamp(0.0, 1.0)
        angles = self.robot[:, 0] + t * (self.robot[:, 1] - self.robot[:, 0])
        posture = torch.zeros(kp.shape[:-2] + (self.hand.n_joints,), dtype=torch.float64)
        posture[..., self.index] = angles
        posture = self.hand.apply_coupling(posture)
        return torch.maximum(torch.minimum(posture, self.limits[:, 1]), self.limits[:, 0]).to(keypoints.dtype)
