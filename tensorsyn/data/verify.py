"""Physics verification of candidate grasps: close the fingers, switch gravity on, hold.

A grasp counts as verified only if, after ``close_time`` s of the position actuators pressing the
pads into the object (gravity off) and ``hold_time`` s with gravity on, the object has moved less
than ``max_drift`` relative to the hand and both virtual fingers of its grasp type (the two sides of
the opposition, GRASP taxonomy) still touch it through at least one of their designated segments. Grasps are simulated in batches with ``mujoco.rollout`` on ``nthread`` threads;
gravity is a model option, so each phase uses its own model copy (``docs/simulation.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import quat_difference, quat_to_matrix
from tensorsyn.sim.rollouts import CTRL_AND_FORCES, BatchedPhysics

# The six load directions of the disturbance test, in the hand frame.
DIRECTIONS = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0], [0, 0, -1.0]])


@dataclass
class VerifyConfig:
    close_time: float = 0.3
    hold_time: float = 2.0
    max_drift: float = 0.02
    max_rotation: float = 0.6
    nthread: int = 2
    chunk: int = 64
    segment_steps: int = 250
    # Six-direction disturbance test after the hold (0 s = off): gravity off, an external force on
    # the object along +-x, +-y, +-z of the hand frame in turn, each for ``disturb_time`` from the
    # held state; ``disturb_load`` newtons, or None for the object's own weight.
    disturb_time: float = 0.0
    disturb_load: float | None = None


@dataclass
class VerifyResult:
    held: np.ndarray  # [B] bool: verified
    drift: np.ndarray  # [B] object displacement relative to the hand during the hold (m)
    rotation: np.ndarray  # [B] object rotation during the hold (rad)
    contacts_ok: np.ndarray  # [B] bool: each virtual finger touches the object with a designated segment
    measured_posture: np.ndarray  # [B, n_joints] joint angles at the end
    directions_held: np.ndarray | None = None  # [B] int: disturbance directions (of 6) held; None when off
    worst_displacement: np.ndarray | None = None  # [B] largest object drift over the six directions (m)


class GraspVerifier(BatchedPhysics):
    """Runs the close / gravity / hold test for batches of grasps of one hand."""

    def __init__(self, hand: HandSpec, physics: PhysicsOptions, config: VerifyConfig | None = None):
        self.cfg = config or VerifyConfig()
        super().__init__(hand, physics, nthread=self.cfg.nthread)

    def verify(self, objects: list[ObjectSpec], grasp_types: list[str], posture: np.ndarray, command: np.ndarray,
               position: np.ndarray, quaternion: np.ndarray) -> VerifyResult:
        """Verify B grasps; arrays are [B, ...] in the hand frame (quaternions w, x, y, z)."""
        B = len(objects)
        out = VerifyResult(np.zeros(B, bool), np.zeros(B), np.zeros(B), np.zeros(B, bool),
                           np.zeros((B, self.hand.n_joints)))
        if self.cfg.disturb_time > 0:
            out.directions_held, out.worst_displacement = np.zeros(B, int), np.zeros(B)
        for start in range(0, B, self.cfg.chunk):
            idx = np.arange(start, min(B, start + self.cfg.chunk))
            self._verify_chunk(idx, objects, grasp_types, posture, command, position, quaternion, out)
        return out

    def _verify_chunk(self, idx, objects, grasp_types, posture, command, position, quaternion, out) -> None:
        pairs = [self.scene_for(objects[i]) for i in idx]
        scenes, closing = [p[0] for p in pairs], [p[1] for p in pairs]
        models = [s.model for s in scenes]
        states = []
        for s, i in zip(scenes, idx):
            data = self.probe(s.model)
            s.set_state(data, posture[i], position[i], quaternion[i])
            mujoco.mj_forward(s.model, data)
            states.append(self.state_of(s.model, data))
        control = np.stack([s.posture_to_ctrl(command[i]) for s, i in zip(scenes, idx)])[:, None, :]
        seg = self.cfg.segment_steps
        state = self.rollout(closing, np.stack(states), control, int(round(self.cfg.close_time / self.dt)), segment=seg)
        start_pose = [s.object_pose_in_hand(self.load(s.model, st, collisions=False)) for s, st in zip(scenes, state)]
        state = self.rollout(models, state, control, int(round(self.cfg.hold_time / self.dt)), segment=seg)
        for k, (s, i) in enumerate(zip(scenes, idx)):
            data = self.load(s.model, state[k])
            p0, q0 = start_pose[k]
            p1, q1 = s.object_pose_in_hand(data)
            out.drift[i] = np.linalg.norm(p1 - p0)
            out.rotation[i] = np.linalg.norm(quat_difference(q1, q0))
            out.contacts_ok[i] = virtual_fingers_touch(s, data, grasp_types[i])
            out.held[i] = out.contacts_ok[i] and out.drift[i] < self.cfg.max_drift and out.rotation[i] < self.cfg.max_rotation
            out.measured_posture[i] = data.qpos[s.hand_qpos_adr]
        if self.cfg.disturb_time > 0:
            self._disturb(idx, scenes, [p[1] for p in pairs], state, control, grasp_types, out)

    def _disturb(self, idx, scenes, weightless_models, state, control, grasp_types, out) -> None:
        """The six-direction test: all 6 x B worlds in one batched rollout (ctrl + xfrc_applied)."""
        B, rows = len(idx), []
        for s, ctrl, m in zip(scenes, control[:, 0], weightless_models):
            load = self.cfg.disturb_load
            if load is None:
                load = float(s.model.body_subtreemass[s.object_body_id]) * float(np.linalg.norm(self.physics.gravity))
            frame = quat_to_matrix(s.hand_quat)  # hand-frame axes in world coordinates (columns)
            for d in DIRECTIONS:
                xfrc = np.zeros((s.model.nbody, 6))
                xfrc[s.object_body_id, :3] = load * (frame @ d)
                rows.append(np.concatenate([ctrl, xfrc.ravel()]))
        models = [m for m in weightless_models for _ in DIRECTIONS]
        start = np.repeat(state, len(DIRECTIONS), axis=0)
        ref = [s.object_pose_in_hand(self.load(s.model, st, collisions=False)) for s, st in zip(scenes, state)]
        final = self.rollout(models, start, np.stack(rows)[:, None, :], int(round(self.cfg.disturb_time / self.dt)),
                             segment=self.cfg.segment_steps, control_spec=CTRL_AND_FORCES)
        for k, (s, i) in enumerate(zip(scenes, idx)):
            held, worst = 0, 0.0
            for j in range(len(DIRECTIONS)):
                data = self.load(s.model, final[k * len(DIRECTIONS) + j])
                p, q = s.object_pose_in_hand(data)
                drift = float(np.linalg.norm(p - ref[k][0]))
                rotation = float(np.linalg.norm(quat_difference(q, ref[k][1])))
                worst = max(worst, drift)
                held += bool(virtual_fingers_touch(s, data, grasp_types[i]) and drift < self.cfg.max_drift
                             and rotation < self.cfg.max_rotation)
            out.directions_held[i], out.worst_displacement[i] = held, worst


def touching_geoms(scene, data) -> set[int]:
    """Ids of the geoms in contact with the scene's object (shared with the 6-DoF grasp executor)."""
    g, out = scene.object_geom_id, set()
    for c in data.contact[: data.ncon]:
        if g in (c.geom1, c.geom2):
            out.add(int(c.geom2 if c.geom1 == g else c.geom1))
    return out


def virtual_fingers_touch(scene, data, grasp_type: str) -> bool:
    """Both virtual fingers of ``grasp_type`` (the two sides of its opposition) touch the object
    through at least one designated segment: the held test of this verification, shared with the
    regrasp experiment (``tensorsyn.regrasp``). Needs collision (``mj_forward`` or a step)."""
    touching = touching_geoms(scene, data)
    contacts = scene.hand.grasp_type_specs[grasp_type].contacts
    return all({scene.point_geom_ids[p] for p, side in contacts.items() if side == vf} & touching for vf in (-1, 1))
