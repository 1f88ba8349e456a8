"""Physics verification of candidate grasps: close the fingers, switch gravity on, hold, disturb.

A grasp whose start state already penetrates deeper than ``max_penetration`` (any contact: hand-hand
or hand-object) fails before any simulation, the common grasp-validation pre-check (DexGraspBench:
penetration > 1 cm fails); otherwise it counts as verified only if, after ``close_time`` s of the position actuators pressing the
pads into the object (gravity off) and ``hold_time`` s with gravity on, the object has moved less
than ``max_drift`` relative to the hand and both virtual fingers of its grasp type (the two sides of
the opposition, GRASP taxonomy) still touch it through at least one of their designated segments,
and then (``disturb_time`` > 0) the same holds under a load of the object's weight along each of
the six directions of the hand frame in turn, gravity off. Grasps are simulated in batches with ``mujoco.rollout`` on ``nthread`` threads;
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
# Recorded displacements stop here (m): past the drift bound the distance says nothing more.
DISPLACEMENT_CAP = 0.05
# The checks a grasp passes to be verified, in the order of ``VerifyResult.checks``: check -> its
# VerifyConfig bound (``contacts``: both virtual fingers touch after the hold, no bound;
# ``disturbance``: all six directions held, failed only by grasps that held the gravity hold).
VERIFY_CHECKS = {"start_penetration": "max_penetration", "contacts": None, "hold_drift": "max_drift",
                 "hold_rotation": "max_rotation", "disturbance": "disturb_load"}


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
    # held state; ``disturb_load`` newtons, or None for the object's own weight. With it on, a grasp
    # is verified when it holds the gravity hold and all six directions.
    disturb_time: float = 2.0
    disturb_load: float | None = None
    # The start state's deepest contact (m, hand-hand or hand-object) above which a grasp fails the
    # pre-check; a self-penetrating hand pushes itself apart when simulation starts.
    max_penetration: float = 0.01


@dataclass
class VerifyResult:
    held: np.ndarray  # [B] bool: verified
    drift: np.ndarray  # [B] object displacement relative to the hand during the hold (m)
    rotation: np.ndarray  # [B] object rotation during the hold (rad)
    contacts_ok: np.ndarray  # [B] bool: each virtual finger touches the object with a designated segment
    measured_posture: np.ndarray  # [B, n_joints] joint angles at the end
    directions_held: np.ndarray | None = None  # [B] int: disturbance directions (of 6) held; None when off
    worst_displacement: np.ndarray | None = None  # [B] largest object drift over the six directions (m, capped)
    penetration: np.ndarray | None = None  # [B] deepest contact of the start state (m): the pre-check
    checks: np.ndarray | None = None  # [B, len(VERIFY_CHECKS)] bool: passed each check (held = all)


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
                           np.zeros((B, self.hand.n_joints)), penetration=np.zeros(B),
                           checks=np.ones((B, len(VERIFY_CHECKS)), bool))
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
            out.penetration[i] = deepest_penetration(data)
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
            out.checks[i, :4] = (out.penetration[i] <= self.cfg.max_penetration, out.contacts_ok[i],  # VERIFY_CHECKS
                                 out.drift[i] < self.cfg.max_drift, out.rotation[i] < self.cfg.max_rotation)  # but the last
            out.held[i] = out.checks[i].all()
            out.measured_posture[i] = data.qpos[s.hand_qpos_adr]
        if self.cfg.disturb_time > 0:
            self._disturb(idx, scenes, [p[1] for p in pairs], state, control, grasp_types, out)

    def _disturb(self, idx, scenes, weightless_models, state, control, grasp_types, out) -> None:
        """The six-direction test: the 6 x B' worlds of the grasps that held the gravity hold in one
        batched rollout (ctrl + xfrc_applied), checked every ``segment_steps``; a world whose object
        has left the drift or rotation bound is stopped there (it failed; with gravity off a slipping
        object would fly on, so its displacement is recorded where it was caught, at most
        ``DISPLACEMENT_CAP``)."""
        nd, held = len(DIRECTIONS), [k for k, i in enumerate(idx) if out.held[i]]
        for k, i in enumerate(idx):  # failed the hold: no direction held
            out.directions_held[i], out.worst_displacement[i] = 0, min(out.drift[i], DISPLACEMENT_CAP)
        if not held:
            return
        rows, models, worlds = [], [], []
        for k in held:
            s, load = scenes[k], self.cfg.disturb_load
            if load is None:
                load = float(s.model.body_subtreemass[s.object_body_id]) * float(np.linalg.norm(self.physics.gravity))
            frame = quat_to_matrix(s.hand_quat)  # hand-frame axes in world coordinates (columns)
            for d in DIRECTIONS:
                xfrc = np.zeros((s.model.nbody, 6))
                xfrc[s.object_body_id, :3] = load * (frame @ d)
                rows.append(np.concatenate([control[k, 0], xfrc.ravel()]))
                models.append(weightless_models[k])
                worlds.append(k)
        rows, worlds = np.stack(rows)[:, None, :], np.array(worlds)
        current = np.repeat(state[held], nd, axis=0)
        ref = {k: scenes[k].object_pose_in_hand(self.load(scenes[k].model, state[k], collisions=False)) for k in held}
        displacement, ok = np.zeros(len(worlds)), np.ones(len(worlds), bool)
        nstep, done = int(round(self.cfg.disturb_time / self.dt)), 0
        while done < nstep and ok.any():
            alive = np.flatnonzero(ok)
            n = min(self.cfg.segment_steps, nstep - done)
            current[alive] = self.rollout([models[w] for w in alive], current[alive], rows[alive], n,
                                          control_spec=CTRL_AND_FORCES)
            done += n
            for w in alive:
                s, (p0, q0) = scenes[worlds[w]], ref[worlds[w]]
                p, q = s.object_pose_in_hand(self.load(s.model, current[w], collisions=done >= nstep))
                displacement[w] = min(float(np.linalg.norm(p - p0)), DISPLACEMENT_CAP)
                ok[w] = displacement[w] < self.cfg.max_drift and float(np.linalg.norm(quat_difference(q, q0))) < self.cfg.max_rotation
                if ok[w] and done >= nstep:  # the end: both virtual fingers still touch
                    ok[w] = virtual_fingers_touch(s, self.probe(s.model), grasp_types[idx[worlds[w]]])
        self._buffers.clear()  # shrinking batches leave one trajectory buffer per size
        for k in held:
            mine = worlds == k
            i = idx[k]
            out.directions_held[i], out.worst_displacement[i] = int(ok[mine].sum()), float(displacement[mine].max())
            out.checks[i, list(VERIFY_CHECKS).index("disturbance")] = out.directions_held[i] == len(DIRECTIONS)
            out.held[i] = out.checks[i].all()


def deepest_penetration(data) -> float:
    """Depth (m, >= 0) of the deepest contact in ``data`` (after collision: ``mj_forward``)."""
    ncon = data.ncon
    return float(max(0.0, -data.contact.dist[:ncon].min())) if ncon else 0.0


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
