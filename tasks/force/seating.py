"""Where and how a prop sits for a recorded grasp: pure geometry of the hand frame and the prop.

The grasp type's contact points give the grasp centre and the opposition axis; the prop's graspable
side is turned onto that axis, a curved prop is shifted until the grasp fingertips' distal capsules
(the geoms that touch it) are equally far from its surface, and it rests on its support in the pose
that puts the wrist highest above it. A ``Capsule`` is (kinematics body, side of the grasp (-1
thumb, +1 fingers), capsule centre and axis in the body frame, half-length, radius).
"""

from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np
import torch
from scipy.optimize import least_squares

from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.rotations import axis_angle_quat, quat_to_matrix

CURVED = ("cylinder", "sphere")   # props whose surface normal depends on where a finger touches
Capsule = tuple[int, int, np.ndarray, np.ndarray, float, float]
Segment = tuple[np.ndarray, np.ndarray, float]


def rot(axis, deg: float) -> np.ndarray:
    """The rotation matrix by ``deg`` degrees about ``axis``."""
    return quat_to_matrix(axis_angle_quat(axis, np.deg2rad(deg)))


def grasp_tips(hand: HandSpec, grasp_type: str, tips: Sequence[str]) -> list[int]:
    """Indices into ``tips`` of the fingertips whose segments the grasp type's contact points lie on."""
    bodies = {hand.contact_points[p].body for p in hand.grasp_type_specs[grasp_type].contacts}
    used = [i for i, t in enumerate(tips) if hand.contact_points[hand.pads[t]].body in bodies]
    if not used:
        raise ValueError(f"grasp type {grasp_type!r}: none of the sensed fingertips {list(tips)} touches the object")
    return used


def grasp_frame(hand: HandSpec, posture: torch.Tensor, grasp_type: str) -> tuple[np.ndarray, np.ndarray]:
    """(grasp centre, unit opposition axis thumb -> fingers), hand frame, from the type's contact points."""
    contacts = hand.grasp_type_specs[grasp_type].contacts
    pts, _ = HandKinematics(hand).points(posture.to(torch.float64), list(contacts))
    sides = torch.tensor(list(contacts.values()), dtype=torch.float64)
    neg, pos = pts[sides < 0].mean(0), pts[sides > 0].mean(0)
    axis = (pos - neg) / (pos - neg).norm()
    return ((neg + pos) / 2).numpy(), axis.numpy()


def lowest_point(obj: ObjectSpec, rot: np.ndarray) -> float:
    """How far the object reaches below its centre (m) when its frame has world rotation ``rot``."""
    up = rot[2]  # world z in the object frame
    if obj.shape == "sphere":
        return obj.size[0]
    if obj.shape == "box":
        return float(np.abs(up) @ np.asarray(obj.size))
    r, h = obj.size
    return float(abs(up[2]) * h + r * np.sqrt(max(0.0, 1 - up[2] ** 2)))


def grasp_capsules(model, hand: HandSpec, grasp_type: str, tips: Sequence[str], used: Sequence[int], prefix: str,
                   kinematics: HandKinematics) -> list[Capsule]:
    """Per grasp fingertip (``used`` indexes ``tips``): the distal capsule of the compiled ``model``
    (geom names under ``prefix``) its pad lies on."""
    sides = {hand.contact_points[p].body: s for p, s in hand.grasp_type_specs[grasp_type].contacts.items()}
    out = []
    for i in used:
        pad = hand.contact_points[hand.pads[tips[i]]]
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, prefix + pad.geom)
        if g < 0 or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            raise ValueError(f"fingertip {tips[i]!r}: pad geom {pad.geom!r} is not a capsule of the compiled model")
        axis = quat_to_matrix(model.geom_quat[g].copy())[:, 2]
        out.append((kinematics.body_id(pad.body), sides[pad.body], model.geom_pos[g].copy(), axis,
                    float(model.geom_size[g][1]), float(model.geom_size[g][0])))
    return out


def capsule_segments(kinematics: HandKinematics, capsules: Sequence[Capsule], posture: torch.Tensor) -> list[Segment]:
    """(end, other end, radius) of each grasp fingertip's distal capsule, hand frame, at ``posture``."""
    rot, pos = (v.numpy() for v in kinematics.body_frames(posture.to(torch.float64)))
    return [(pos[b] + rot[b] @ (c - half * a), pos[b] + rot[b] @ (c + half * a), radius)
            for b, _, c, a, half, radius in capsules]


def surface(obj: ObjectSpec, segments: Sequence[Segment], centre: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(clearance (m), unit outward surface normal [n, 3]) of each capsule from a curved prop with its
    centre and rotation: the normal at the capsule's closest point, along which it presses."""
    s = np.linspace(0.0, 1.0, 41)[:, None]
    clearance, normal = [], []
    for a, b, radius in segments:
        rel = a + s * (b - a) - centre
        if obj.shape == "cylinder":  # distance from the axis
            rel = rel - np.outer(rel @ rot[:, 2], rot[:, 2])
        dist = np.linalg.norm(rel, axis=-1)
        k = int(dist.argmin())
        clearance.append(dist[k] - radius - obj.size[0])
        normal.append(rel[k] / max(dist[k], 1e-12))
    return np.asarray(clearance), np.asarray(normal)


def placement(hand: HandSpec, obj: ObjectSpec, segments: Sequence[Segment], posture: torch.Tensor, grasp_type: str,
              obj_quat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(object centre, object rotation, opposition axis) in the hand frame for the grasp at ``posture``
    (``segments``: its capsules there).

    The graspable side is turned onto the opposition axis of the grasp type's contact points. A
    box is centred between them: its flat faces oppose whichever part of the pads touches. A
    curved prop (cylinder, sphere) is seated where the grasp fingertips' distal capsules, the
    geoms that touch it, are equally far from its surface, so the fingers reach it together: centred
    between the pad points, the middle finger's tip met the chips can first (at the open
    posture), pushed it across its support until the others touched, and the three settled where
    their normals did not balance (docs/simulation.md)."""
    centre, axis = grasp_frame(hand, posture, grasp_type)
    r = quat_to_matrix(obj_quat)
    side = r @ obj.side_axis(obj.sides[0]).numpy()
    side = side if side @ axis >= 0 else -side
    cross, dot = np.cross(side, axis), float(np.clip(side @ axis, -1.0, 1.0))
    if np.linalg.norm(cross) > 1e-9:
        r = rot(cross / np.linalg.norm(cross), np.rad2deg(np.arccos(dot))) @ r
    if obj.shape in CURVED:
        def unequal(shift):
            clearance = surface(obj, segments, centre + shift, r)[0]
            return np.concatenate([clearance - clearance.mean(), 0.01 * shift])  # no drift along a cylinder's axis
        centre = centre + least_squares(unequal, np.zeros(3), xtol=1e-10).x
    return centre, r, axis


def squeeze_misalignment(hand: HandSpec, obj: ObjectSpec, kinematics: HandKinematics, capsules: Sequence[Capsule],
                         posture: torch.Tensor, grasp_type: str, obj_quat) -> float:
    """Angle (degrees) by which the thumb's side fails to oppose the fingers' side when the grasp at
    ``posture`` squeezes the prop seated for it: between the mean outward surface normal under the
    thumb-side capsules and the opposite of the mean under the finger-side ones. Zero: a squeeze
    with equal finger forces balances on its normal forces alone. More: the normals' sum points
    sideways and the fingertips' friction carries it, an internal tangential force the
    controller's f_t reads as load (the chips can's seed-0 and seed-1 tripods, 24 degrees: 2.1-3.8 N
    sideways at 4.4-6.2 N mean normal force, on its support). A box's opposed flat faces: zero."""
    if obj.shape not in CURVED:
        return 0.0
    segments = capsule_segments(kinematics, capsules, posture)
    centre, r, _ = placement(hand, obj, segments, posture, grasp_type, obj_quat)
    normal = surface(obj, segments, centre, r)[1]
    side = np.array([c[1] for c in capsules])
    thumb, fingers = normal[side < 0].mean(0), normal[side > 0].mean(0)
    cos = -(thumb @ fingers) / max(np.linalg.norm(thumb) * np.linalg.norm(fingers), 1e-12)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def resting_rotation(obj: ObjectSpec, grasp: tuple[np.ndarray, np.ndarray, np.ndarray], tip_segments: Sequence[Segment],
                     grasp_type: str) -> tuple[np.ndarray, np.ndarray]:
    """(object world rotation, hand world rotation) for the seated ``grasp`` (:func:`placement`): the
    prop rests on a face (a cylinder on an end) and, among those poses and 30-degree turns about the
    vertical whose grasp fingertips stay above the prop's base, the wrist is highest above it. The
    supports collide with the prop only, so a pose with a fingertip below the base puts it inside the
    support, under the prop: the boxes' wrist-highest pose held them between the thumb on top and the
    index and middle 1.3-2.4 cm inside the support, and the retreat after the release lifted them off again."""
    c, rot_ho, _ = grasp
    faces = [np.eye(3), rot([1, 0, 0], 180)]
    if obj.shape != "cylinder":
        faces += [rot([1, 0, 0], 90), rot([1, 0, 0], -90), rot([0, 1, 0], 90), rot([0, 1, 0], -90)]
    best = None
    for face in faces:
        for yaw in range(0, 360, 30):
            rot_wo = rot([0, 0, 1], yaw) @ face
            rot_wh = rot_wo @ rot_ho.T
            tips = min(min((rot_wh @ (a - c))[2], (rot_wh @ (b - c))[2]) - r for a, b, r in tip_segments)
            if tips < -lowest_point(obj, rot_wo):
                continue
            height = float((rot_wh @ -c)[2]) / np.linalg.norm(c)
            if best is None or height > best[0] + 1e-9:
                best = (height, rot_wo, rot_wh)
    if best is None:
        raise ValueError(f"prop {obj.name!r}, grasp type {grasp_type!r}: in no resting pose do the "
                         "grasp fingertips stay above the prop's base; the hand cannot close on it from its support")
    return best[1], best[2]


def restrict_contacts(model, prop_geom: int, hand_root: int, fingers: set[int]) -> None:
    """Collision bit 2 on the prop, the world's geoms and the grasp fingers' distal segments (``fingers``, body ids) only."""
    for geom in range(model.ngeom):
        body = model.geom_bodyid[geom]
        if geom == prop_geom:
            model.geom_contype[geom], model.geom_conaffinity[geom] = 2, 2
        elif model.body_rootid[body] != hand_root or body in fingers:
            model.geom_conaffinity[geom] |= 2
