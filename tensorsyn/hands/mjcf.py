"""Load a configured hand's MJCF as a clean, self-contained hand model.

The source MJCF (e.g. gymnasium-robotics' ``reach.xml``) comes with a floor, target sites and a
light; only the configured ``root_body`` subtree (plus its defaults, assets, tendons, actuators and
contact pairs) is kept, with the mount at the origin. ``hand_spec_to_mjspec`` is the single place
that turns a :class:`HandSpec` into MuJoCo; the composer entity and the physics checks both use it.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from tensorsyn.hands.spec import HandSpec


def hand_spec_to_mjspec(hand: HandSpec) -> mujoco.MjSpec:
    """An ``MjSpec`` holding only the hand, its mount body at the world origin with identity pose."""
    spec = mujoco.MjSpec.from_file(str(hand.mjcf_path))
    root = spec.body(hand.root_body)
    if root is None:
        raise ValueError(f"hand {hand.name!r}: root_body {hand.root_body!r} not found in {hand.mjcf_path}")
    for body in list(spec.worldbody.bodies):
        if body.name != hand.root_body:
            spec.delete(body)
    for element in list(spec.worldbody.geoms) + list(spec.worldbody.sites) + list(spec.worldbody.lights):
        spec.delete(element)
    root.pos = [0.0, 0.0, 0.0]
    root.quat = [1.0, 0.0, 0.0, 0.0]
    root.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # drop the source euler
    if hand.gravcomp:
        stack = [root]
        while stack:
            body = stack.pop()
            body.gravcomp = 1.0
            stack.extend(body.bodies)
    if hand.actuator is not None:
        kp, limit = hand.actuator["kp"], hand.actuator["force_range"]
        for act in spec.actuators:
            if act.gainprm[0] != -act.biasprm[1] or act.biasprm[1] == 0:
                raise ValueError(f"hand {hand.name!r}: `actuator` sets position servos, but {act.name!r} in "
                                 f"{hand.mjcf_path} is not a position actuator")
            act.gainprm[0], act.biasprm[1] = kp, -kp
            act.forcerange = [-limit, limit]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    spec.meshdir = str((hand.mjcf_path.parent / spec.meshdir).resolve())
    spec.texturedir = str((hand.mjcf_path.parent / spec.texturedir).resolve())
    return spec


def hand_model(hand: HandSpec) -> mujoco.MjModel:
    """The compiled hand-only model, cached on the hand description. Treat it as read-only."""
    model = hand.__dict__.get("_mj_model")
    if model is None:
        model = hand_spec_to_mjspec(hand).compile()
        missing = [j for j in hand.joints if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) < 0]
        if missing:
            raise ValueError(f"hand {hand.name!r}: joints {missing} are not in {hand.mjcf_path}")
        missing = [b for b in hand.body_names if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) < 0]
        if missing:
            raise ValueError(f"hand {hand.name!r}: bodies {missing} (conf/hand/{hand.name}.yaml) are not in "
                             f"the {hand.root_body!r} subtree of {hand.mjcf_path}")
        hand.__dict__["_mj_model"] = model
    return model


def joint_limits(hand: HandSpec) -> torch.Tensor:
    """[n_joints, 2] lower/upper limits (radians) in the hand's joint order, from the MJCF."""
    model = hand_model(hand)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in hand.joints]
    return torch.as_tensor(np.asarray(model.jnt_range[ids]), dtype=torch.float32)
