"""Procedural human grasp demonstrations on the tool objects, in the ContactPose schema (synthetic).

ContactPose is not on this machine, so this stands in for it: a simple human hand skeleton (21
keypoints, OpenPose order) closes around one part of a tool (:mod:`tensorsyn.tools`) with a wrap
whose flexion grows as the part gets thinner, and is placed so the mean of its thumb, index and
middle fingertips sits on the part. Each participant has a hand size, a posture bias and a
preferred grasp position; each intent mostly picks its part (``consistency``), so the clusters
and their spread look like the thesis' Figure 6.5, not like two clean points. The output has the
keys of :mod:`tensorsyn.data.contactpose`, so everything downstream takes either.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from tensordict import TensorDict

from tensorsyn.data.contactpose import grasp_tensordict
from tensorsyn.rotations import quat_to_matrix
from tensorsyn.tools import INTENTS, ToolPart, ToolSpec, tool

# Human skeleton at scale 1 (m): fingers along +z, palm facing -y, thumb on the +x side.
_MCP = {"index": (0.025, 0.0, 0.09), "middle": (0.005, 0.0, 0.095), "ring": (-0.013, 0.0, 0.09), "little": (-0.03, 0.0, 0.08)}
_LENGTHS = {"index": (0.043, 0.025, 0.02), "middle": (0.047, 0.028, 0.022), "ring": (0.043, 0.026, 0.021),
            "little": (0.034, 0.02, 0.019), "thumb": (0.045, 0.032, 0.028)}
_CMC = np.array([0.02, -0.012, 0.025])
_THUMB_BASE = np.array([0.6, -0.2, 0.77])
_PALM_IN = np.array([0.0, -1.0, 0.0])
TIPS = (4, 8, 12)   # thumb, index, middle fingertip keypoints: the grasp point (thesis 6.1.1)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return v * np.cos(angle) + np.cross(axis, v) * np.sin(angle) + axis * (axis @ v) * (1 - np.cos(angle))


def _chain(base: np.ndarray, direction: np.ndarray, axis: np.ndarray, flex: Sequence[float], lengths) -> list[np.ndarray]:
    """Keypoints of a planar chain: each bone turns by ``flex[i]`` about ``axis`` from the previous one."""
    points, p, d = [], base, direction
    for angle, length in zip(flex, lengths):
        d = _rotate(d, axis, angle)
        p = p + length * d
        points.append(p)
    return points


def hand_keypoints(flex: np.ndarray, abduction: np.ndarray, thumb: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """[21, 3] keypoints in the hand frame. ``flex`` [4, 3] (MCP, PIP, DIP per finger, rad),
    ``abduction`` [4] (rad, away from the middle finger), ``thumb`` [4]: opposition, CMC, MCP, IP flexion.

    Each flexion is the angle between the adjacent bones (for the MCPs: with zero abduction), so
    :mod:`tensorsyn.hands.retarget` reads back what went in (tested).
    """
    kp = [np.zeros(3), _CMC * scale]
    d0 = _rotate(_THUMB_BASE / np.linalg.norm(_THUMB_BASE), np.array([0.0, 0.0, 1.0]), -thumb[0])
    d0 = _rotate(d0, np.cross(d0, _PALM_IN), thumb[1])
    thumb_axis = np.cross(d0, np.array([-1.0, -1.0, 0.0]) / np.sqrt(2))
    kp += _chain(kp[1], d0, thumb_axis, (0.0, thumb[2], thumb[3]), np.asarray(_LENGTHS["thumb"]) * scale)
    for i, finger in enumerate(("index", "middle", "ring", "little")):
        mcp = np.asarray(_MCP[finger]) * scale
        palm_dir = mcp / np.linalg.norm(mcp)
        sign = {"index": 1.0, "middle": 0.0, "ring": -1.0, "little": -1.0}[finger]
        d = _rotate(palm_dir, np.array([0.0, 1.0, 0.0]), -sign * abduction[i]) if sign else palm_dir
        axis = np.cross(d, _PALM_IN)
        d_flexed = _rotate(d, axis, flex[i, 0])
        kp.append(mcp)
        kp += _chain(mcp, d_flexed, axis, (0.0, flex[i, 1], flex[i, 2]), np.asarray(_LENGTHS[finger]) * scale)
    return np.stack(kp)


def _grasp_posture(part: ToolPart, intent: str, bias: np.ndarray, rng: np.random.Generator):
    """Finger angles of a wrap around ``part``: thinner parts close more, handoff grasps less."""
    closure = np.clip((0.05 - part.radius) / 0.04, 0.0, 1.0) * (1.0 if intent == "use" else 0.75)
    flex = np.array([0.45 + 0.6 * closure, 0.6 + 0.7 * closure, 0.35 + 0.45 * closure])
    flex = np.clip(flex[None, :] + bias[:12].reshape(4, 3) + rng.normal(0, 0.08, (4, 3)), 0.0, 1.55)
    abduction = np.clip(0.1 + bias[12:16] + rng.normal(0, 0.04, 4), 0.0, 0.35)
    thumb = np.array([0.5 + 0.5 * closure, 0.5 + 0.3 * closure, 0.2 + 0.4 * closure, 0.3 + 0.5 * closure])
    thumb = np.clip(thumb + bias[16:20] + rng.normal(0, 0.06, 4), 0.0, 1.3)
    return flex, abduction, thumb


def _place(kp: np.ndarray, point: np.ndarray, approach: float, twist: float) -> np.ndarray:
    """Keypoints in the tool frame: the finger axis along the tool's x, the palm facing its axis
    from ``approach`` (rad from +z about x), tips' mean on ``point``."""
    x = np.array([1.0, 0.0, 0.0])
    y = np.array([0.0, np.sin(approach), np.cos(approach)])  # hand +y: out of the palm's back
    z = np.cross(x, y)
    rot = np.stack([x, y, z], axis=1)
    rot = rot @ np.stack([_rotate(e, np.array([0.0, 1.0, 0.0]), twist) for e in np.eye(3)], axis=1)
    local = kp @ rot.T
    return local + (point - local[list(TIPS)].mean(0))


def generate_demonstrations(tools: Sequence[str] = ("hammer", "flashlight", "bulb"), n_participants: int = 50,
                            grasps_per_session: int = 5, consistency: float = 0.85, seed: int = 0,
                            ) -> tuple[TensorDict, list[str]]:
    """Grasps of every participant x intent x tool, ``grasps_per_session`` each; returns (grasps, tool names)."""
    if not 0.0 <= consistency <= 1.0:
        raise ValueError(f"consistency={consistency}: must be in [0, 1]")
    rng = np.random.default_rng(seed)
    specs: list[ToolSpec] = [tool(t) for t in tools]
    rows = {k: [] for k in ("keypoints", "object_pose", "intent", "participant", "object_id")}
    for p in range(1, n_participants + 1):
        scale = rng.normal(1.0, 0.07)
        bias = rng.normal(0.0, 0.1, 20)
        prefer = rng.normal(0.0, 0.25)  # preferred position along a part, in half-lengths
        for intent in INTENTS:
            for obj_id, spec in enumerate(specs):
                for _ in range(grasps_per_session):
                    wanted = spec.part_for(intent)
                    part = wanted if rng.random() < consistency else next(q for q in spec.parts if q is not wanted)
                    along = np.clip(prefer + rng.normal(0, 0.2), -0.7, 0.7) * part.half_length
                    point = np.asarray(part.pos) + np.array([along, 0.0, 0.0]) + rng.normal(0, 0.004, 3)
                    kp = hand_keypoints(*_grasp_posture(part, intent, bias, rng), scale=scale)
                    kp = _place(kp, point, rng.normal(0.0, 0.5), rng.normal(0.0, 0.15))
                    yaw = rng.uniform(-np.pi, np.pi)
                    pose = np.eye(4)
                    pose[:3, :3] = quat_to_matrix([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
                    pose[:3, 3] = [0.5 + rng.normal(0, 0.03), rng.normal(0, 0.03), spec.rest_height]
                    rows["keypoints"].append(kp)
                    rows["object_pose"].append(pose)
                    rows["intent"].append(INTENTS.index(intent))
                    rows["participant"].append(p)
                    rows["object_id"].append(obj_id)
    return grasp_tensordict(**rows), [s.name for s in specs]
