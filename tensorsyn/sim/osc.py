"""Operational space control (Khatib 1987) of an arm's end effector on MuJoCo Jacobians.

The policy commands an end-effector displacement; the controller keeps a Cartesian target pose,
moves it by the displacement (never further than ``max_lead`` ahead of the end effector) and
turns the pose error into joint velocities with the dynamically consistent inverse
``J# = M^-1 J^T (J M^-1 J^T)^-1`` of the arm's Jacobian, plus a null-space pull towards a rest
posture. The arm tracks them with its velocity actuators (the Jaco's), i.e. position control of
the integrated joint angles, as thesis 6.1.2 does.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tensorsyn.rotations import axis_angle_quat, quat_difference, quat_mul, quat_to_matrix


class UnreachablePose(RuntimeError):
    """No arm configuration puts the end effector at a requested pose (out of reach, or only inside
    the world's fixed geoms): a set-up failure of the episode that asked for it, not a crash."""


def orientation_error(target_quat: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Rotation vector [3] (world frame) that takes ``quat`` to ``target_quat``."""
    return quat_to_matrix(quat) @ quat_difference(target_quat, quat)  # the difference is in the frame of quat


class OperationalSpaceController:
    """Joint velocities [n] that drive body ``body_id``'s pose towards a target pose.

    ``dof_ids`` are the arm's dofs (the hand's fingers are not part of the arm's task); ``qpos_ids``
    their joint positions (the rest posture is in those coordinates).
    """

    def __init__(self, model: mujoco.MjModel, body_id: int, dof_ids, qpos_ids, *, gain: float = 10.0,
                 null_gain: float = 1.0, damping: float = 1e-3, max_lead: float = 0.05, max_lead_rot: float = 0.5,
                 rest_qpos=None):
        self.model, self.body_id = model, int(body_id)
        self.dof_ids, self.qpos_ids = np.asarray(dof_ids), np.asarray(qpos_ids)
        self.gain, self.null_gain, self.damping = gain, null_gain, damping
        self.max_lead, self.max_lead_rot = max_lead, max_lead_rot
        self.rest = None if rest_qpos is None else np.asarray(rest_qpos, dtype=float)
        self.target_pos = np.zeros(3)
        self.target_quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._mass = np.zeros((model.nv, model.nv))

    def pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return data.xpos[self.body_id].copy(), data.xquat[self.body_id].copy()

    def reset(self, data: mujoco.MjData) -> None:
        """Target = the current pose (call after kinematics)."""
        self.target_pos, self.target_quat = self.pose(data)

    def jacobian(self, data: mujoco.MjData) -> np.ndarray:
        """[6, n] linear then angular Jacobian of the body's origin w.r.t. the arm's dofs."""
        mujoco.mj_jacBody(self.model, data, self._jacp, self._jacr, self.body_id)
        return np.concatenate([self._jacp, self._jacr])[:, self.dof_ids]

    def displace(self, data: mujoco.MjData, dpos, drot=None) -> None:
        """Move the target by ``dpos`` (m, world) and ``drot`` (rotation vector, world), kept near the body."""
        pos, quat = self.pose(data)
        lead = np.clip(self.target_pos + np.asarray(dpos, dtype=float) - pos, -self.max_lead, self.max_lead)
        self.target_pos = pos + lead
        if drot is not None and np.any(drot):
            angle = float(np.linalg.norm(drot))
            target = quat_mul(axis_angle_quat(np.asarray(drot, dtype=float) / max(angle, 1e-12), angle), self.target_quat)
            if np.linalg.norm(orientation_error(target, quat)) <= self.max_lead_rot:
                self.target_quat = target

    def joint_velocity(self, data: mujoco.MjData) -> np.ndarray:
        """Khatib's operational-space law at velocity level, with null-space posture control."""
        pos, quat = self.pose(data)
        error = np.concatenate([self.target_pos - pos, orientation_error(self.target_quat, quat)])
        jac = self.jacobian(data)
        mujoco.mj_fullM(self.model, data, self._mass)
        m = self._mass[np.ix_(self.dof_ids, self.dof_ids)]
        m_inv_jt = np.linalg.solve(m, jac.T)
        lam = np.linalg.inv(jac @ m_inv_jt + self.damping * np.eye(6))
        j_sharp = m_inv_jt @ lam
        qdot = j_sharp @ (self.gain * error)
        if self.rest is not None:
            null = np.eye(len(self.dof_ids)) - j_sharp @ jac
            qdot += null @ (self.null_gain * (self.rest - data.qpos[self.qpos_ids]))
        return qdot


def solve_ik(model: mujoco.MjModel, data: mujoco.MjData, body_id: int, dof_ids, qpos_ids, pos, quat,
             iters: int = 300, damping: float = 1e-2, tol: float = 1e-4) -> float:
    """Damped least squares IK writing ``data.qpos[qpos_ids]``; returns the final position error (m)."""
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    lo, hi = model.jnt_range[model.dof_jntid[dof_ids]].T
    limited = model.jnt_limited[model.dof_jntid[dof_ids]].astype(bool)
    err = np.inf
    for _ in range(iters):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        e = np.concatenate([pos - data.xpos[body_id], orientation_error(quat, data.xquat[body_id])])
        err = float(np.linalg.norm(e[:3]))
        if err < tol and np.linalg.norm(e[3:]) < 1e-3:
            break
        mujoco.mj_jacBody(model, data, jacp, jacr, body_id)
        jac = np.concatenate([jacp, jacr])[:, dof_ids]
        dq = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), e)
        q = data.qpos[qpos_ids] + 0.5 * dq
        data.qpos[qpos_ids] = np.where(limited, np.clip(q, lo, hi), q)
    return err
