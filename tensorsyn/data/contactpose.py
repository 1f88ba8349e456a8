"""Read human grasps from a local copy of the ContactPose dataset (thesis 6.1.1); nothing is downloaded.

On-disk layout (as the ContactPose API reads it)::

    <root>/full<participant>_<intent>/<object>/annotations.json      intent: use | handoff

``annotations.json`` holds ``hands``: two entries (left, right) with ``valid``, ``moving`` and
``joints`` (21 x 3 metres, OpenPose order: wrist, then 4 keypoints per finger from thumb to
little), and ``frames``: per frame ``hTo`` (per hand, the object pose in a moving hand's frame) and
``oTw`` (the world pose in the object frame), each ``{"translation": [3], "rotation": [w, x, y, z]}``.
Joints are in the object frame unless the hand is ``moving``, then in the hand frame and moved
into the object frame with ``inv(hTo)``, as the ContactPose API does.

A grasp dataset here (also what :mod:`tensorsyn.data.demonstrations` generates) is a TensorDict
[n_grasps] with the keys below; ``object_id`` indexes the returned ``objects`` list.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDict

from tensorsyn.data.store import DatasetError
from tensorsyn.rotations import matrix_to_quat, quat_to_matrix
from tensorsyn.runs import read_json
from tensorsyn.tools import INTENTS

KEYPOINTS = "keypoints"               # [21, 3] f32, hand keypoints in the object frame (m)
OBJECT_POSITION = "object_position"   # [3] f32, object position in the world (m)
OBJECT_ROTATION = "object_rotation"   # [4] f32, object orientation in the world (w, x, y, z)
INTENT = "intent"                     # [2] f32, one-hot over INTENTS
PARTICIPANT = "participant"           # [] i64
OBJECT_ID = "object_id"               # [] i64, index into the objects list
N_KEYPOINTS = 21
HANDS = ("left", "right")
_SESSION = re.compile(r"^full(\d+)_(use|handoff)$")


def pose_matrix(pose: dict, where: str) -> np.ndarray:
    """4x4 transform of a ContactPose pose dict; ``where`` names it in errors."""
    try:
        t, q = np.asarray(pose["translation"], dtype=float), np.asarray(pose["rotation"], dtype=float)
    except (KeyError, TypeError) as e:
        raise DatasetError(f"{where}: a pose needs 'translation' and 'rotation' ({e})") from None
    if t.shape != (3,) or q.shape != (4,) or not np.isfinite(q).all() or np.linalg.norm(q) < 1e-9:
        raise DatasetError(f"{where}: bad pose translation {t.tolist()} / rotation {q.tolist()}")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quat_to_matrix(q), t
    return T


def _session_grasps(path: Path, frame: int, hands: Sequence[str]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(keypoints in the object frame [21, 3], object pose in the world 4x4) per valid hand."""
    try:
        ann = read_json(path)
        frames, hand_entries = ann["frames"], ann["hands"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise DatasetError(f"{path}: not a ContactPose annotations file ({e!r})") from None
    if not 0 <= frame < len(frames):
        raise DatasetError(f"{path}: frame={frame} but the session has {len(frames)} frames")
    w_T_o = np.linalg.inv(pose_matrix(frames[frame]["oTw"], f"{path} frames[{frame}].oTw"))
    out = []
    for side, hand in zip(HANDS, hand_entries):
        if side not in hands or not hand.get("valid", False):
            continue
        joints = np.asarray(hand.get("joints"), dtype=float)
        if joints.shape != (N_KEYPOINTS, 3) or not np.isfinite(joints).all():
            raise DatasetError(f"{path}: hands[{side}].joints must be {N_KEYPOINTS}x3 finite, got {joints.shape}")
        if hand.get("moving", False):
            h_T_o = pose_matrix(frames[frame]["hTo"][HANDS.index(side)], f"{path} frames[{frame}].hTo[{side}]")
            o_T_h = np.linalg.inv(h_T_o)
            joints = joints @ o_T_h[:3, :3].T + o_T_h[:3, 3]
        out.append((joints, w_T_o))
    return out


def load_contactpose(root: str | Path, objects: Sequence[str] | None = None,
                     participants: Sequence[int] | None = None, intents: Sequence[str] = INTENTS,
                     frame: int = 0, hands: Sequence[str] = ("right",)) -> tuple[TensorDict, list[str]]:
    """All grasps under ``root`` (filtered by object, participant, intent, hand) and the object names."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"ContactPose root {root}: no such directory")
    bad = [i for i in intents if i not in INTENTS] + [h for h in hands if h not in HANDS]
    if bad:
        raise DatasetError(f"unknown intents/hands {bad}: intents are {INTENTS}, hands {HANDS}")
    rows = []
    for session in sorted(root.iterdir()):
        m = _SESSION.match(session.name)
        if not m or not session.is_dir():
            continue
        p, intent = int(m.group(1)), m.group(2)
        if intent not in intents or (participants is not None and p not in participants):
            continue
        for obj_dir in sorted(d for d in session.iterdir() if d.is_dir()):
            if objects is not None and obj_dir.name not in objects:
                continue
            ann = obj_dir / "annotations.json"
            if not ann.is_file():
                raise DatasetError(f"{obj_dir}: no annotations.json")
            rows += [(p, intent, obj_dir.name, kp, T) for kp, T in _session_grasps(ann, frame, hands)]
    if not rows:
        raise DatasetError(f"{root}: no grasps for objects={objects} participants={participants} intents={list(intents)}")
    names = sorted({r[2] for r in rows}) if objects is None else [o for o in objects if any(r[2] == o for r in rows)]
    return grasp_tensordict(
        keypoints=np.stack([r[3] for r in rows]),
        object_pose=np.stack([r[4] for r in rows]),
        intent=[INTENTS.index(r[1]) for r in rows],
        participant=[r[0] for r in rows],
        object_id=[names.index(r[2]) for r in rows],
    ), names


def grasp_tensordict(keypoints, object_pose, intent, participant, object_id) -> TensorDict:
    """The human-grasp schema from arrays: keypoints [n, 21, 3], object poses [n, 4, 4], labels [n]."""
    keypoints = torch.as_tensor(np.asarray(keypoints), dtype=torch.float32)
    pose = np.asarray(object_pose, dtype=float)
    n = keypoints.shape[0]
    return TensorDict({
        KEYPOINTS: keypoints,
        OBJECT_POSITION: torch.as_tensor(pose[:, :3, 3], dtype=torch.float32),
        OBJECT_ROTATION: torch.as_tensor(np.stack([matrix_to_quat(T[:3, :3]) for T in pose]), dtype=torch.float32),
        INTENT: torch.nn.functional.one_hot(torch.as_tensor(intent), len(INTENTS)).float(),
        PARTICIPANT: torch.as_tensor(participant, dtype=torch.int64),
        OBJECT_ID: torch.as_tensor(object_id, dtype=torch.int64),
    }, batch_size=[n])
