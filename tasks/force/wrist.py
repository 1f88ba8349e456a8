"""What carries the hand along the waypoints (``conf/force.yaml`` ``task.wrist``): a strategy per mount.

:class:`WeldedWrist`: the wrist is a free body welded to a mocap target on the waypoints, so it has
real velocities and friction at the fingertips can carry the prop (a mocap-rooted hand has zero
velocity). :class:`ArmWrist`: the hand at the wrist of a robot arm (``conf/robot/jaco.yaml``, a
factory called with the arena and the hand, e.g. :class:`tasks.arm.JacoRobot`) whose operational
space controller makes the wrist follow them; ``base_offsets`` places its base per episode.
Both: ``attach`` (before the scene is built), ``place_base`` (per episode, on the MJCF), ``reset``
(the first waypoint), ``drive`` (each substep), ``pose`` (the commanded wrist pose) and
``tracking_error`` (a row's extra metrics).
"""

from __future__ import annotations

from typing import Callable, Sequence

import mujoco
import numpy as np
from dm_control import mjcf

from tensorsyn.rotations import quat_conj, quat_mul, quat_rotate
from tensorsyn.sim.osc import UnreachablePose, orientation_error


class WeldedWrist:
    """The free wrist welded to the mocap target: it follows the waypoints exactly, nothing to place or score."""

    mount = "weld"

    def attach(self, arena, hand):
        """The hand entity to build the scene with: None, the scene makes its own."""
        return None

    def place_base(self, root_mjcf, scene, trajectory, start_posture: np.ndarray, open_time: float) -> None:
        """Nothing stands anywhere."""

    def reset(self, physics, scene, pos, quat) -> None:
        data = physics.data.ptr
        data.mocap_pos[scene.mocap_id], data.mocap_quat[scene.mocap_id] = pos, quat
        free = scene.mount_qpos_adr[0]
        data.qpos[free:free + 7] = np.concatenate([pos, quat])
        data.qvel[scene.model.jnt_dofadr[scene.model.body_jntadr[scene.mount_body_id]] + np.arange(6)] = 0.0

    def drive(self, physics, scene, pos, quat) -> None:
        data = physics.data.ptr
        data.mocap_pos[scene.mocap_id], data.mocap_quat[scene.mocap_id] = pos, quat

    def pose(self, physics, scene) -> tuple[np.ndarray, np.ndarray]:
        return physics.data.mocap_pos[scene.mocap_id].copy(), physics.data.mocap_quat[scene.mocap_id].copy()

    def tracking_error(self) -> dict[str, float]:
        return {}


class ArmWrist:
    """The hand at a robot arm's wrist, the arm's end effector (the palm) following the waypoints.

    ``base_offsets`` (along, lateral, height; m; ``conf/force.yaml`` robot_base_offsets) are tried in
    turn per episode in the horizontal frame of the fingers' direction at the first waypoint, so that
    every prop's grasp pose (the wrist's yaw follows the prop's resting pose) starts within the arm's
    reach; the first from which the arm reaches the start pose and follows the waypoints is used.
    From a single base the 6-DoF arm met its wrist singularity in the turns of some episodes and not
    of others. None: the robot's own base_pos.
    """

    mount = "fixed"

    def __init__(self, robot: Callable, base_offsets: Sequence[Sequence[float]] | None):
        if base_offsets is not None and (not len(base_offsets) or any(len(o) != 3 for o in base_offsets)):
            raise ValueError(f"robot_base_offsets={base_offsets}: expected a list of [along, lateral, height] offsets (m)")
        self._factory, self._base_offsets = robot, base_offsets
        self.robot = self.frame = None
        self._wrist = None                 # commanded wrist (mount) pose
        self._err_sum, self._err_max, self._err_n = 0.0, 0.0, 0

    def attach(self, arena, hand):
        self.robot = self._factory(arena, hand)
        self.frame = mjcf.get_attachment_frame(self.robot.entity.mjcf_model)
        return self.robot.hand

    def place_base(self, root_mjcf, scene, trajectory, start_posture: np.ndarray, open_time: float) -> None:
        if self._base_offsets is None:
            return
        pos, quat, _ = trajectory.pose(0.0)
        fingers = quat_rotate(quat, [0.0, 0.0, 1.0])[:2]
        if np.linalg.norm(fingers) < 1e-6:
            raise ValueError("robot_base_offsets: the hand points straight down at the first waypoint; give base_pos instead")
        along = fingers / np.linalg.norm(fingers)
        lateral = np.array([-along[1], along[0]])
        for a, b, height in self._base_offsets:
            self.frame.pos = [*(pos[:2] + a * along + b * lateral), height]
            if self._follows(mjcf.Physics.from_mjcf_model(root_mjcf), scene, trajectory, start_posture, open_time):
                return
        raise UnreachablePose(f"jaco: from none of robot_base_offsets={[list(o) for o in self._base_offsets]} does the arm "
                              "reach the start pose and follow the waypoints within its joint speed limits")

    def _follows(self, physics, scene, trajectory, start_posture, open_time: float, dt: float = 0.05) -> bool:
        """Whether, with the base where the MJCF has it now (``physics`` compiled from it), the arm
        reaches the start pose clear of the table and follows the waypoints up to the release."""
        data, model = physics.data.ptr, physics.model.ptr
        data.qpos[scene.hand_qpos_adr] = start_posture  # the hand's wrist joints set the palm's place on the mount
        self.robot.bind(physics)
        mujoco.mj_kinematics(model, data)
        try:
            self.robot.reset(physics, *self._palm_target(scene, data, *trajectory.pose(0.0)[:2]))
        except UnreachablePose:
            return False
        poses = (self._palm_target(scene, data, *trajectory.pose(t)[:2]) for t in np.arange(dt, open_time, dt))
        return self.robot.follows(physics, poses, dt)

    def _palm_target(self, scene, data, pos, quat) -> tuple[np.ndarray, np.ndarray]:
        """The palm pose (the arm's end effector) that puts the wrist (mount) at (``pos``, ``quat``)
        with the hand's wrist joints as they are now: the palm moves relative to the mount."""
        m, p = scene.mount_body_id, self.robot.palm_id
        inv = quat_conj(data.xquat[m])
        rel_pos, rel_quat = quat_rotate(inv, data.xpos[p] - data.xpos[m]), quat_mul(inv, data.xquat[p])
        return np.asarray(pos, float) + quat_rotate(quat, rel_pos), quat_mul(quat, rel_quat)

    def reset(self, physics, scene, pos, quat) -> None:
        """The arm joints by IK for the first waypoint (the hand joints at the start posture)."""
        data = physics.data.ptr
        self.robot.bind(physics)
        mujoco.mj_kinematics(physics.model.ptr, data)
        self.robot.reset(physics, *self._palm_target(scene, data, pos, quat))
        self._wrist = (pos, quat)
        self._err_sum, self._err_max, self._err_n = 0.0, 0.0, 0

    def drive(self, physics, scene, pos, quat) -> None:
        """The OSC target and joint velocities that move the palm towards the pose putting the wrist there."""
        data = physics.data.ptr
        self._wrist = (pos, quat)
        err = float(np.linalg.norm(data.xpos[scene.mount_body_id] - pos))
        self._err_sum, self._err_max, self._err_n = self._err_sum + err, max(self._err_max, err), self._err_n + 1
        palm_pos, palm_quat = self._palm_target(scene, data, pos, quat)
        osc = self.robot.osc
        self.robot.displace(physics, palm_pos - osc.target_pos, orientation_error(palm_quat, osc.target_quat))

    def pose(self, physics, scene) -> tuple[np.ndarray, np.ndarray]:
        return tuple(np.array(v, dtype=float) for v in self._wrist)

    def tracking_error(self) -> dict[str, float]:
        """Mean and largest distance (mm) of the wrist from its commanded waypoint pose."""
        return {"wrist_error_mm": 1000 * self._err_sum / max(1, self._err_n), "wrist_error_max_mm": 1000 * self._err_max}


def mount(robot: Callable | None, base_offsets: Sequence[Sequence[float]] | None) -> WeldedWrist | ArmWrist:
    """The wrist strategy for ``conf/force.yaml``'s ``robot`` group: none selected (null) welds the free
    wrist; a robot factory (``conf/robot/*.yaml``) carries the hand at its wrist, its base at ``base_offsets``."""
    return WeldedWrist() if robot is None else ArmWrist(robot, base_offsets)
