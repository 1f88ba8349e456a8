"""The hand on a robot: the Kinova Jaco arm (dm-control) with the hand at its wrist, or a floating base.

Both robots give a task the same calls: :meth:`reset` puts the palm at a world pose,
:meth:`displace` moves the commanded end-effector pose (and writes the arm's controls),
:meth:`observation` is the robot's state. So a task's action (end-effector displacement + hand action) and reward are the same
whichever robot carries the hand. Each is a ``conf/robot/`` entry (``_target_`` with ``_partial_``: the
task calls it with its arena and the hand); a new robot is a class with these calls and a YAML file.

* :class:`JacoHand` is a reusable composer entity: ``JacoArm`` with a :class:`~tensorsyn.sim.hand.HandEntity`
  attached at its wrist site. :class:`JacoRobot` drives it with the operational space controller
  (:mod:`tensorsyn.sim.osc`) through the Jaco's velocity actuators.
* :class:`FloatingRobot`: the hand on a free joint, welded to a mocap body (a 6-DoF base that
  yields to contacts instead of pushing through the table).
"""

from __future__ import annotations

import collections
import itertools

import mujoco
import numpy as np
from dm_control import composer, mjcf
from dm_control.entities.manipulators.kinova import JacoArm

from tensorsyn.sim.hand import HandEntity
from tensorsyn.hands import HandSpec, hand_model
from tensorsyn.rotations import axis_angle_quat, quat_conj, quat_difference, quat_mul, quat_rotate
from tensorsyn.sim.osc import OperationalSpaceController, UnreachablePose, solve_ik


def palm_in_mount(hand: HandSpec) -> tuple[np.ndarray, np.ndarray]:
    """Palm body (``hand.palm_body``) pose (pos, quat) in the hand's mount frame at the reference posture."""
    model = hand_model(hand)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.palm_body)
    mount = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.root_body)
    inv = quat_conj(data.xquat[mount])
    return quat_rotate(inv, data.xpos[palm] - data.xpos[mount]), quat_mul(inv, data.xquat[palm])


class JacoHand(composer.Entity):
    """Kinova Jaco arm with ``hand`` fixed at its wrist site (``hand_pos``/``hand_quat`` in the site frame)."""

    def _build(self, hand: HandSpec, hand_pos=(0.0, 0.0, 0.0), hand_quat=(1.0, 0.0, 0.0, 0.0), name: str = "jaco_hand"):
        self._mjcf_root = mjcf.RootElement(model=name)
        self._arm = JacoArm()
        self._hand = HandEntity(hand, mount="fixed")
        self.attach(self._arm)
        frame = self._arm.attach(self._hand, self._arm.wrist_site)
        frame.pos, frame.quat = list(hand_pos), list(hand_quat)

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def arm(self) -> JacoArm:
        return self._arm

    @property
    def hand(self) -> HandEntity:
        return self._hand


class _Robot:
    """What the task needs from a robot; ``bind`` after the model is compiled."""

    hand: HandEntity
    spec: HandSpec

    palm_id: int
    state_qpos: np.ndarray  # qpos addresses of the robot's state (its observation)

    def bind(self, physics) -> None:
        self.palm_id = int(physics.bind(self.hand.mjcf_model.find("body", self.spec.palm_body)).element_id)

    def palm_pose(self, physics) -> tuple[np.ndarray, np.ndarray]:
        d = physics.data.ptr
        return d.xpos[self.palm_id].copy(), d.xquat[self.palm_id].copy()

    def observation(self, physics) -> np.ndarray:
        return physics.data.ptr.qpos[self.state_qpos].copy()


def rotvec_quat(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions [B, 4] of rotation vectors [B, 3] (0 -> identity)."""
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    return np.concatenate([np.cos(angle / 2), 0.5 * np.sinc(angle / (2 * np.pi)) * rotvec], axis=-1)


class FloatingRobot(_Robot):
    """The hand on a free joint welded to a mocap body; displacements move the mocap body."""

    name = "floating"

    def __init__(self, arena: composer.Arena, hand: HandSpec, *, weld_solref=(0.02, 1.0), max_lead: float = 0.05,
                 max_lead_rot: float = 0.5):
        self.hand = HandEntity(hand, mount="fixed")
        self.spec = hand
        self._frame = arena.add_free_entity(self.hand)
        self._mocap = arena.mjcf_model.worldbody.add("body", name="hand_base_target", mocap="true")
        arena.mjcf_model.equality.add("weld", name="hand_base_weld", body1=self._mocap,
                                      body2=self.hand.mount_body, solref=list(weld_solref))
        self._palm_pos, self._palm_quat = palm_in_mount(hand)
        self.max_lead, self.max_lead_rot = max_lead, max_lead_rot

    def bind(self, physics) -> None:
        super().bind(physics)
        self._target = physics.bind(self._mocap)  # a mocap body binds to mocap_pos / mocap_quat
        self._joint = physics.bind(self._frame.freejoint)
        self.state_qpos = np.arange(7) + int(self._joint.qposadr)  # the base pose (position, quaternion)
        body = mujoco.mj_name2id(physics.model.ptr, mujoco.mjtObj.mjOBJ_BODY, self._mocap.full_identifier)
        self.mocap_id = int(physics.model.body_mocapid[body])

    def reset(self, physics, palm_pos, palm_quat) -> None:
        """Base and target such that the palm is at (``palm_pos``, ``palm_quat``) in the world."""
        mount_quat = quat_mul(palm_quat, quat_conj(self._palm_quat))
        mount_pos = np.asarray(palm_pos, float) - quat_rotate(mount_quat, self._palm_pos)
        self._joint.qpos = np.concatenate([mount_pos, mount_quat])
        self._joint.qvel = 0.0
        self._target.mocap_pos, self._target.mocap_quat = mount_pos, mount_quat

    def displace(self, physics, dpos, drot) -> None:
        d = physics.data.ptr
        pos, quat = self.moved_target(d.qpos[None, self.state_qpos], d.mocap_pos[None, self.mocap_id],
                                      d.mocap_quat[None, self.mocap_id], np.asarray(dpos, float)[None],
                                      None if drot is None else np.asarray(drot, float)[None])
        d.mocap_pos[self.mocap_id], d.mocap_quat[self.mocap_id] = pos[0], quat[0]

    def moved_target(self, base, target_pos, target_quat, dpos, drot):
        """The base target (pos [B, 3], quat [B, 4]) after the palm's displacements ``dpos`` [B, 3]
        and rotations ``drot`` [B, 3] (world-frame rotation vectors about the palm, or None) from the
        target (``target_pos``, ``target_quat``); ``base`` [B, 7] is the base's pose (the free joint's
        qpos). The target never runs more than ``max_lead`` (m) ahead of the base, nor turns more than
        ``max_lead_rot`` (rad) from it (a rotation that would is not taken, as in the OSC's ``displace``):
        a target turned on while the hand is blocked would wrench it through the table. The turn is
        about the palm, not the base (29 cm behind it on the Shadow), so a rotation does not also
        sweep the palm across the table. One world or a batch of them."""
        base = np.asarray(base, dtype=float)
        quat = np.array(target_quat, dtype=float)
        palm = target_pos + quat_rotate(quat, np.broadcast_to(self._palm_pos, dpos.shape))
        if drot is not None:
            turned = quat_mul(rotvec_quat(drot), quat)
            lead = np.linalg.norm(quat_difference(turned, base[:, 3:]), axis=-1)
            quat = np.where((lead <= self.max_lead_rot)[:, None], turned, quat)
        pos = palm + dpos - quat_rotate(quat, np.broadcast_to(self._palm_pos, dpos.shape))
        return base[:, :3] + np.clip(pos - base[:, :3], -self.max_lead, self.max_lead), quat


class JacoRobot(_Robot):
    """The Jaco with the hand at its wrist, its end effector (the palm) under operational space control."""

    name = "jaco"

    def __init__(self, arena: composer.Arena, hand: HandSpec, *, base_pos=(0.1, 0.3, 0.3),
                 hand_pos=(0.0, 0.0, 0.0), hand_quat=(1.0, 0.0, 0.0, 0.0), osc: dict | None = None,
                 ik_seeds=((0.07, 1.39, 2.01, 0.87, 1.96, -1.6), (-3.01, 4.13, 2.43, -2.27, 2.1, -0.59),
                           (0.1, 2.15, 4.22, -0.84, -2.04, -1.96))):
        self.entity = JacoHand(hand, hand_pos, hand_quat)
        self.hand = self.entity.hand
        self.spec = hand
        frame = arena.attach(self.entity)
        frame.pos = list(base_pos)
        self._osc_kwargs = dict(osc or {})
        self._q_home = None
        self._ik_seeds = np.asarray(ik_seeds, dtype=float).reshape(-1, 6)

    def bind(self, physics) -> None:
        super().bind(physics)
        model = physics.model.ptr
        joints = physics.bind(self.entity.arm.joints)
        self._qpos_ids, self._dof_ids = np.asarray(joints.qposadr), np.asarray(joints.dofadr)
        self.state_qpos = self._qpos_ids  # the arm's joints
        self._act = physics.bind(self.entity.arm.actuators)
        self._vmax = np.asarray(self._act.ctrlrange)[:, 1].copy()
        self.osc = OperationalSpaceController(model, self.palm_id, self._dof_ids, self._qpos_ids, **self._osc_kwargs)
        self._mount_id = int(physics.bind(self.hand.mount_body).element_id)

    def reset(self, physics, palm_pos, palm_quat) -> None:
        """Arm joints by IK so the palm is at the pose (solved once per pose and cached).

        The IK starts from the last start pose, then from each of ``ik_seeds``, then from up to 100
        random postures (a fixed generator); the first solution whose links clear the world's fixed
        geoms (table, floor) is taken: an elbow-down solution starts the arm 29 cm inside the table,
        and the contact solver throws it across the scene.
        """
        d, m = physics.data.ptr, physics.model.ptr
        base = m.body_pos[m.body_rootid[self.palm_id]]  # a task may move the base between episodes
        key = (tuple(np.round(palm_pos, 4)), tuple(np.round(palm_quat, 4)), tuple(np.round(base, 4)))
        if self._q_home is None or self._q_home[0] != key:
            rng = np.random.default_rng(0)
            randoms = (rng.uniform(-np.pi, np.pi, 6) + np.array([0.0, np.pi, np.pi, 0.0, 0.0, 0.0]) * rng.integers(0, 2)
                       for _ in range(100))
            starts = ([self._q_home[1]] if self._q_home is not None else []) + list(self._ik_seeds)
            for q0 in itertools.chain(starts, randoms):
                d.qpos[self._qpos_ids] = q0
                err = solve_ik(m, d, self.palm_id, self._dof_ids, self._qpos_ids, palm_pos, palm_quat)
                if err <= 0.01 and self._clears_world(m, d):
                    break
            else:
                raise UnreachablePose(f"jaco: no start pose for the palm at {np.round(palm_pos, 3).tolist()} from "
                                   f"robot.ik_seeds: out of reach or inside the table (last IK error {err:.3f} m)")
            self._q_home = (key, d.qpos[self._qpos_ids].copy())
        d.qpos[self._qpos_ids] = self._q_home[1]
        d.qvel[self._dof_ids] = 0.0
        self.osc.rest = self._q_home[1].copy()
        mujoco.mj_kinematics(physics.model.ptr, d)
        self.osc.reset(d)
        self._mount_quat = d.xquat[self._mount_id].copy()

    def follows(self, physics, palm_poses, dt: float, tol: float = 0.005, window: float = 0.5) -> bool:
        """Whether the arm, from its current joints, can put the palm at each of ``palm_poses`` (one
        every ``dt`` seconds) in turn: inverse kinematics from the previous solution reaches each
        within ``tol`` (m), and over every ``window`` seconds no joint moves further than its
        velocity limit allows. A turn through the 6-DoF arm's wrist singularity fails: there the
        operational space controller asked the wrist joints for 10-27 times their limits, and the
        palm lagged its waypoints by 30 cm. A window, not a step: passing near the singularity on
        the place descent took joint 5 to 2.6 times its limit for 50 ms, and the arm followed."""
        d, m = physics.data.ptr, physics.model.ptr
        path = collections.deque([d.qpos[self._qpos_ids].copy()], maxlen=max(1, int(round(window / dt))) + 1)
        for pos, quat in palm_poses:
            if solve_ik(m, d, self.palm_id, self._dof_ids, self._qpos_ids, pos, quat, iters=200) > tol:
                return False
            path.append(d.qpos[self._qpos_ids].copy())
            if np.any(np.abs(path[-1] - path[0]) > self._vmax * dt * (len(path) - 1)):
                return False
        return True

    def _clears_world(self, m, d) -> bool:
        """No robot geom penetrates a geom fixed to the world by more than 1 mm at the current qpos."""
        mujoco.mj_forward(m, d)
        root = m.body_rootid[self.palm_id]
        n = d.ncon
        b1, b2 = m.body_rootid[m.geom_bodyid[d.contact.geom1[:n]]], m.body_rootid[m.geom_bodyid[d.contact.geom2[:n]]]
        against_world = ((b1 == root) & (b2 == 0)) | ((b2 == root) & (b1 == 0))
        return not bool((d.contact.dist[:n][against_world] < -1e-3).any())

    def displace(self, physics, dpos, drot) -> None:
        """New target (``drot``: a world-frame rotation vector about the palm), and the joint velocities
        towards it (held by the actuators over the control step).

        The palm's orientation target follows the hand's own wrist joints (the arm holds the mount's
        orientation): otherwise the arm fights every wrist motion of the hand action, the OSC's
        commands saturate and the palm drifts off while the policy commands nothing.
        """
        d = physics.data.ptr
        if drot is not None and np.any(drot):
            angle = float(np.linalg.norm(drot))
            self._mount_quat = quat_mul(axis_angle_quat(np.asarray(drot, float) / angle, angle), self._mount_quat)
        self.osc.target_quat = quat_mul(self._mount_quat, quat_mul(quat_conj(d.xquat[self._mount_id]), d.xquat[self.palm_id]))
        self.osc.displace(d, dpos, None)
        self._act.ctrl = np.clip(self.osc.joint_velocity(physics.data.ptr), -self._vmax, self._vmax)


