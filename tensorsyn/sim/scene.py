"""The one place that assembles a grasping world: arena + hand (+ one prop), and its raw-MuJoCo view.

Composer tasks use ``scene.arena`` as their root entity; the batched physics verification uses
``scene.model`` with ``mujoco.mj_step`` / ``mujoco.rollout`` and the index maps below, so both
simulate exactly the same MJCF. Raw names are dm-control's scoped names (``shadow/robot0:FFJ3``,
``box_small/geom``); the index maps are computed from them, so callers need no names at all.

Frames: postures are in ``hand.joints`` order; object poses passed to :meth:`GraspScene.set_state`
are in the hand frame (the mount body, ``hand.root_body`` = ``hand.frame_body``); ``hand_pose``
places the mount in the world, where gravity is -z; by default at the origin turned by the hand's
``world_quat`` (``conf/hand/<hand>.yaml``: palm down, fingers along world +x).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import composer, mjcf

from tensorsyn.sim.arena import GraspArena
from tensorsyn.sim.hand import HandEntity
from tensorsyn.sim.props import Prop
from tensorsyn.hands import HandSpec, hand_model
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import quat_conj, quat_mul, quat_rotate

IDENTITY = (1.0, 0.0, 0.0, 0.0)

# Fields of an MjModel that depend on the prop's size and mass, copied by `object_variant`.
_GEOM_FIELDS = ("geom_size", "geom_rbound", "geom_aabb", "geom_friction", "geom_rgba")
_BODY_FIELDS = ("body_mass", "body_inertia", "body_ipos", "body_iquat")

_OBJ = mujoco.mjtObj


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, element) -> int:
    i = mujoco.mj_name2id(model, kind, element.full_identifier)
    if i < 0:
        raise KeyError(f"{element.full_identifier!r} not in the compiled scene")
    return i


def _in_subtree(model: mujoco.MjModel, root: int) -> np.ndarray:
    """[nbody] bool: the body is ``root`` or below it (the hand, not an arm that carries it)."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for b in range(root + 1, model.nbody):  # MuJoCo orders bodies parent before child
        inside[b] = inside[model.body_parentid[b]]
    return inside


@dataclass
class GraspScene:
    """A compiled grasping world and the index maps to drive it from postures and object poses.

    All ids and addresses refer to ``model`` (and to any :meth:`object_variant` of it). Object
    fields are ``None`` for a scene without an object; mount fields are empty / -1 where the mount
    has none (``mount_qpos_adr`` and ``mount_actuator_ids`` for ``slides``, ``mocap_id`` for ``mocap`` and ``weld``, whose free joint is ``mount_qpos_adr[0]``).
    """

    hand: HandSpec
    obj: ObjectSpec | None
    physics: PhysicsOptions
    mount: str
    hand_pos: np.ndarray            # [3] world position of the mount (initial pose if it moves)
    hand_quat: np.ndarray           # [4] world orientation of the mount, (w, x, y, z)
    arena: GraspArena
    hand_entity: HandEntity
    prop: Prop | None
    root: mjcf.RootElement
    model: mujoco.MjModel
    hand_qpos_adr: np.ndarray       # [n_joints] qpos address of each hand joint, posture order
    hand_dof_adr: np.ndarray        # [n_joints] dof address of each hand joint
    actuator_ids: np.ndarray        # [n_act] the hand's actuators
    actuator_joint_index: np.ndarray  # [n_act] posture index each of them drives
    ctrl_range: np.ndarray          # [n_act, 2]
    fingertip_site_ids: np.ndarray  # [n_tips] in hand.fingertips order
    point_geom_ids: dict[str, int]  # contact point name -> geom id
    hand_geom_ids: np.ndarray       # all collision geoms of the hand
    mount_body_id: int
    mount_qpos_adr: np.ndarray      # [3] slide joints x, y, z (slides mount)
    mount_actuator_ids: np.ndarray  # [3] their position actuators (slides mount)
    mocap_id: int                   # index into data.mocap_pos (mocap mount)
    object_qpos_adr: np.ndarray | None = None  # [7] free joint: position, quaternion (world)
    object_dof_adr: np.ndarray | None = None   # [6]
    object_body_id: int | None = None
    object_geom_id: int | None = None
    condim: int = 4

    @property
    def n_joints(self) -> int:
        return self.hand.n_joints

    def posture_to_ctrl(self, posture: np.ndarray) -> np.ndarray:
        """``ctrl`` [..., nu] holding ``posture`` [..., n_joints], clipped to the ctrl ranges.

        Coupled joints (no actuator) are ignored; mount actuators get 0 (mount at its pose).
        """
        posture = np.asarray(posture, dtype=float)
        ctrl = np.zeros(posture.shape[:-1] + (self.model.nu,))
        ctrl[..., self.actuator_ids] = np.clip(posture[..., self.actuator_joint_index],
                                               self.ctrl_range[:, 0], self.ctrl_range[:, 1])
        return ctrl

    def hand_to_world(self, pos, quat=IDENTITY) -> tuple[np.ndarray, np.ndarray]:
        """A pose in the hand frame (at the mount's initial pose) expressed in the world."""
        return self.hand_pos + quat_rotate(self.hand_quat, pos), quat_mul(self.hand_quat, quat)

    def set_state(self, data: mujoco.MjData, posture, obj_pos=None, obj_quat=IDENTITY) -> None:
        """Reset ``data``, then put the hand at ``posture`` (also as ctrl) and the object at its pose.

        ``posture`` [n_joints] is written as given: apply ``hand.apply_coupling`` first if needed.
        ``obj_pos`` / ``obj_quat`` are in the hand frame; everything starts at rest. Kinematics are
        not computed: call ``mj_forward`` / ``mj_kinematics`` or step.
        """
        mujoco.mj_resetData(self.model, data)  # also puts a mocap mount back at hand_pose
        posture = np.asarray(posture, dtype=float)
        data.qpos[self.hand_qpos_adr] = posture
        data.ctrl[:] = self.posture_to_ctrl(posture)
        if obj_pos is not None:
            if self.obj is None:
                raise ValueError("this scene has no object")
            pos, quat = self.hand_to_world(obj_pos, obj_quat)
            data.qpos[self.object_qpos_adr] = np.concatenate([pos, quat / np.linalg.norm(quat)])

    def object_pose_in_hand(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Object position and orientation (w, x, y, z) in the current mount frame (needs kinematics)."""
        mount_pos, mount_quat = data.xpos[self.mount_body_id], data.xquat[self.mount_body_id]
        inv = quat_conj(mount_quat)
        b = self.object_body_id
        return quat_rotate(inv, data.xpos[b] - mount_pos), quat_mul(inv, data.xquat[b])

    def object_variant(self, obj: ObjectSpec) -> mujoco.MjModel:
        """A copy of ``model`` holding ``obj`` instead (same shape): new size, mass, friction, rgba.

        Only arrays are edited (then ``mj_setConst``): about 10 ms against 0.3 s for a rebuild, and
        the size signature stays, so a list of variants can go to one ``mujoco.rollout`` call and
        every id of this scene holds for all of them.
        """
        if self.obj is None or obj.shape != self.obj.shape:
            raise ValueError(f"object_variant needs an object of shape {getattr(self.obj, 'shape', None)!r}")
        src, (g, b) = _prop_model(obj, self.condim), (self.object_geom_id, self.object_body_id)
        model = copy.copy(self.model)
        for name in _GEOM_FIELDS:
            getattr(model, name)[g] = getattr(src, name)[0]
        for name in _BODY_FIELDS:
            getattr(model, name)[b] = getattr(src, name)[1]
        adr, num = model.body_bvhadr[b], model.body_bvhnum[b]
        model.bvh_aabb[adr:adr + num] = src.bvh_aabb[src.body_bvhadr[1]:src.body_bvhadr[1] + num]
        mujoco.mj_setConst(model, mujoco.MjData(model))
        return model


def _prop_model(obj: ObjectSpec, condim: int) -> mujoco.MjModel:
    """A world with only the free prop, compiled under the same compiler settings as the scene."""
    arena = composer.Arena()
    arena.add_free_entity(Prop(obj, condim=condim))
    return mujoco.MjModel.from_xml_string(arena.mjcf_model.to_xml_string())


def _hand_centre(hand: HandSpec) -> np.ndarray:
    """Mean fingertip position at the hand's reference posture, in the mount frame."""
    model = hand_model(hand)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ids = [mujoco.mj_name2id(model, _OBJ.mjOBJ_SITE, s) for s in hand.fingertips.values()]
    return data.site_xpos[ids].mean(axis=0) - data.xpos[mujoco.mj_name2id(model, _OBJ.mjOBJ_BODY, hand.root_body)]


def build_grasp_scene(hand: HandSpec, obj: ObjectSpec | None, physics: PhysicsOptions,
                      mount: str = "fixed", hand_pose=None, *,
                      condim: int = 4, floor_z: float | None = None,
                      camera_offset=(0.0, -0.35, 0.1), arena: GraspArena | None = None,
                      hand_entity: HandEntity | None = None) -> GraspScene:
    """Assemble arena, hand (mounted at ``hand_pose`` = (pos, quat); None: the origin, ``hand.world_quat``)
    and ``obj``, and compile.

    The object starts between the fingertips of the reference posture; :meth:`GraspScene.set_state`
    places it. A ``camera`` named "hand" looks at that point from ``camera_offset`` (world frame).
    ``arena``: a caller-built arena (e.g. with support surfaces) used instead of a new one.
    ``hand_entity``: a hand the caller already attached inside ``arena`` (e.g. at a robot arm's
    wrist, :mod:`tasks.arm`); ``mount`` is then ignored and ``hand_pose`` is only the nominal pose.
    """
    if hand.frame_body != hand.root_body:
        raise ValueError(f"hand {hand.name!r}: the scene's hand frame is the mount; frame_body must be root_body")
    if hand_pose is None:
        hand_pose = ((0.0, 0.0, 0.0), hand.world_quat)
    pos = np.asarray(hand_pose[0], dtype=float)
    quat = np.asarray(hand_pose[1], dtype=float)
    quat = quat / np.linalg.norm(quat)
    arena = arena if arena is not None else GraspArena(floor_z=floor_z)
    if hand_entity is None:
        hand_entity = HandEntity(hand, mount=mount)
        hand_frame = hand_entity.attach_to(arena, pos, quat)
    else:
        hand_frame, mount = mjcf.get_attachment_frame(hand_entity.mjcf_model), hand_entity.mount
    centre = pos + quat_rotate(quat, _hand_centre(hand))
    arena.add_camera("hand", centre + np.asarray(camera_offset, dtype=float), centre)
    prop = prop_frame = None
    if obj is not None:
        prop = Prop(obj, condim=condim)
        prop_frame = arena.add_free_entity(prop)
        prop_frame.pos = centre
    physics.apply_to_mjcf(arena.mjcf_model)
    model = mjcf.Physics.from_mjcf_model(arena.mjcf_model).model.ptr

    joint_ids = [_id(model, _OBJ.mjOBJ_JOINT, j) for j in hand_entity.joints]
    posture_index = {j: i for i, j in enumerate(joint_ids)}
    actuator_ids = np.array([_id(model, _OBJ.mjOBJ_ACTUATOR, a) for a in hand_entity.actuators], dtype=int)
    if np.any(model.actuator_trntype[actuator_ids] != mujoco.mjtTrn.mjTRN_JOINT):
        raise ValueError(f"hand {hand.name!r}: only joint actuators are supported")
    frame_id = _id(model, _OBJ.mjOBJ_BODY, hand_frame)
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    mount_joints = [_id(model, _OBJ.mjOBJ_JOINT, j) for j in hand_entity.mount_joints]
    scene = GraspScene(
        hand=hand, obj=obj, physics=physics, mount=mount, hand_pos=pos, hand_quat=quat,
        arena=arena, hand_entity=hand_entity, prop=prop, root=arena.mjcf_model, model=model,
        hand_qpos_adr=model.jnt_qposadr[joint_ids].copy(),
        hand_dof_adr=model.jnt_dofadr[joint_ids].copy(),
        actuator_ids=actuator_ids,
        actuator_joint_index=np.array([posture_index[j] for j in model.actuator_trnid[actuator_ids, 0]], dtype=int),
        ctrl_range=model.actuator_ctrlrange[actuator_ids].copy(),
        fingertip_site_ids=np.array([_id(model, _OBJ.mjOBJ_SITE, s) for s in hand_entity.fingertip_sites], dtype=int),
        point_geom_ids={n: _id(model, _OBJ.mjOBJ_GEOM, g) for n, g in hand_entity.point_geoms.items()},
        hand_geom_ids=np.flatnonzero(collides & _in_subtree(model, frame_id)[model.geom_bodyid]),
        mount_body_id=_id(model, _OBJ.mjOBJ_BODY, hand_entity.mount_body),
        mount_qpos_adr=model.jnt_qposadr[mount_joints].copy() if mount_joints else np.zeros(0, dtype=int),
        mount_actuator_ids=np.array([_id(model, _OBJ.mjOBJ_ACTUATOR, a) for a in hand_entity.mount_actuators], dtype=int),
        mocap_id=int(model.body_mocapid[frame_id] if hand_entity.mount_target is None
                     else model.body_mocapid[_id(model, _OBJ.mjOBJ_BODY, hand_entity.mount_target)]),
        condim=condim,
    )
    if obj is not None:
        body = _id(model, _OBJ.mjOBJ_BODY, prop_frame)
        jnt = model.body_jntadr[body]
        scene.object_body_id = body
        scene.object_geom_id = _id(model, _OBJ.mjOBJ_GEOM, prop.geom)
        scene.object_qpos_adr = model.jnt_qposadr[jnt] + np.arange(7)
        scene.object_dof_adr = model.jnt_dofadr[jnt] + np.arange(6)
    return scene
