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
from tensorsyn.rotations import quat_difference
from tensorsyn.sim.rollouts import BatchedPhysics


@dataclass
class VerifyConfig:
    close_time: float = 0.3
    hold_time: float = 2.0
    max_drift: float = 0.02
    max_rotation: float = 0.6
    nthread: int = 2
    chunk: int = 64
    segment_steps: int = 250


@dataclass
class VerifyResult:
    held: np.ndarray  # [B] bool: verified
    drift: np.ndarray  # [B] object displacement relative to the hand during the hold (m)
    rotation: np.ndarray  # [B] object rotation during the hold (rad)
    contacts_ok: np.ndarray  # [B] bool: each virtual finger touches the object with a designated segment
    measured_posture: np.ndarray  # [B, n_joints] joint angles at the end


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
