"""Physics evaluation of 6-DoF grasps (thesis 5.1.1): close, shake the wrist, gravity on, hold.

The hand is mounted on the scene's three slide joints at the world origin (palm down); the object
starts at its pose in the hand frame while the fingers start from a partly opened version of the
grasp posture. Phases, all open-loop so they run in ``mujoco.rollout``:

1. close (gravity off): the finger targets ramp from the open start to the grasp posture;
2. shake (gravity off): the mount moves left-right, then forward-back (sinusoid);
3. hold (gravity on, mount at rest): the grasp succeeds if the object never moves more than
   ``max_drift`` from where it was when gravity came on and still touches the hand at the end.

Throughput: the hold runs in segments; after each segment grasps whose object already drifted past
``max_drift`` are failures whatever happens next, so they leave the batch (exact early termination:
the criterion is the maximum drift over the checkpoints). Held grasps always run the full hold:
stopping objects that look settled early was measured twice and dropped, because grasps that drop
late creep beforehand exactly like held ones (docs/simulation.md: a settled-window rule agreed with
the full hold on at most 93%). The cost is the physics (97% of the CPU time is in
``mujoco.rollout``), so the throughput knob is the timestep (``timestep``, agreement with dt 0.002
measured by tests/benchmarks/test_graspgen_bench.py). Gravity is a model option, so the first two
phases use a weightless copy of each model (docs/simulation.md). State buffers are preallocated
once per chunk and segment length.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from tensorsyn.data.verify import touching_geoms
from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.sim.rollouts import BatchedPhysics


@dataclass
class ExecutionConfig:
    close_time: float = 0.5         # s, finger targets ramp from the open start to the posture
    shake_time: float = 1.0         # s, half left-right, half forward-back
    shake_amplitude: float = 0.015  # m
    shake_frequency: float = 3.0    # Hz
    hold_time: float = 5.0          # s with gravity on (thesis: held 5 s)
    open_fraction: float = 0.3      # start posture = (1 - f) * posture: fingers partly opened
    max_drift: float = 0.03         # m, object motion relative to the hand during the hold
    timestep: float | None = None   # overrides physics.timestep (the throughput knob)
    segment_time: float = 0.5       # s between early-termination checks in the hold
    early_stop: bool = True
    nthread: int = 2
    chunk: int = 128


@dataclass
class ExecutionResult:
    held: np.ndarray             # [B] bool
    drift: np.ndarray            # [B] max object drift relative to the hand during the hold (m)
    object_grasp_size: np.ndarray  # [B] thumb-index tip distance with the object, end of shake (m)
    measured_posture: np.ndarray   # [B, n_joints] joint angles when gravity comes on
    steps: int                     # mj_steps simulated in total (all grasps)
    # Failure modes (tests/benchmarks/heuristic_diagnosis.py tabulates them per grasp type):
    start_penetration: np.ndarray | None = None  # [B] deepest hand-object overlap at the start state (m, >= 0)
    close_digits: np.ndarray | None = None       # [B, len(hand.digits) + 1] digits (then the palm) touching at the end of close
    drop_time: np.ndarray | None = None          # [B] s into the hold when the drift passed max_drift (inf: never)


class GraspExecutor(BatchedPhysics):
    """Runs the close / shake / hold test on batches of (object, posture, object pose) grasps."""

    def __init__(self, hand: HandSpec, physics: PhysicsOptions, config: ExecutionConfig | None = None):
        self.cfg = config or ExecutionConfig()
        if self.cfg.timestep is not None:
            physics = dataclasses.replace(physics, timestep=float(self.cfg.timestep))
        super().__init__(hand, physics, nthread=self.cfg.nthread, mount="slides")
        a, b = hand.grasp_size_tips
        self._tips = [list(hand.fingertips).index(a), list(hand.fingertips).index(b)]
        self._digit_maps: dict[str, dict[int, int]] = {}

    def _digit_of_geom(self, scene) -> dict[int, int]:
        """Hand geom id -> index of its digit in ``hand.digits`` (the palm and other bodies: len(digits))."""
        if scene.obj.name in self._digit_maps:
            return self._digit_maps[scene.obj.name]
        m = scene.model
        digit_of = {b: k for k, bodies in enumerate(self.hand.digits.values()) for b in bodies}
        body = {}  # scene body names carry the hand entity's namespace: "<model>/<MJCF body name>"
        for i in range(m.nbody):
            k = digit_of.get(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i).rsplit("/", 1)[-1])
            if k is not None:
                body[i] = k
        self._digit_maps[scene.obj.name] = {int(g): body.get(int(m.geom_bodyid[g]), len(self.hand.digits))
                                            for g in scene.hand_geom_ids}
        return self._digit_maps[scene.obj.name]

    def _penetration(self, scene, data) -> float:
        """Deepest overlap (m) between the object and a hand geom in ``data``'s contacts."""
        g, hand = scene.object_geom_id, set(scene.hand_geom_ids.tolist())
        depth = [-c.dist for c in data.contact[: data.ncon]
                 if g in (c.geom1, c.geom2) and (c.geom2 if c.geom1 == g else c.geom1) in hand]
        return max([0.0, *depth])

    def _start(self, scene, data, target: np.ndarray, position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
        """Put ``data`` in the start state of one grasp (fingers at the open start of the coupled
        ``target``, object at its pose, contacts computed); returns the open start posture."""
        start = (1.0 - self.cfg.open_fraction) * target
        scene.set_state(data, start, position, quaternion)
        mujoco.mj_forward(scene.model, data)
        return start

    def start_overlap(self, objects: list[ObjectSpec], posture: np.ndarray, position: np.ndarray,
                      quaternion: np.ndarray) -> np.ndarray:
        """[B] deepest hand-object overlap (m) in the state :meth:`execute` starts these grasps from:
        the placement check of the generation (a finger inside the object at the start is pushed out
        by the contact solver, not closed on)."""
        targets = self.hand.apply_coupling(torch.as_tensor(np.asarray(posture, dtype=float))).numpy()
        out = np.zeros(len(objects))
        for i, (obj, target) in enumerate(zip(objects, targets)):
            scene = self.scene_for(obj)[0]
            data = self.probe(scene.model)
            self._start(scene, data, target, np.asarray(position[i], float), np.asarray(quaternion[i], float))
            out[i] = self._penetration(scene, data)
        return out

    def _steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.dt)))

    def execute(self, objects: list[ObjectSpec], posture: np.ndarray, position: np.ndarray,
                quaternion: np.ndarray) -> ExecutionResult:
        """Evaluate B grasps: postures [B, n_joints] (radians), object poses in the hand frame."""
        B = len(objects)
        posture, position, quaternion = (np.asarray(a, dtype=float) for a in (posture, position, quaternion))
        for name, a, width in (("posture", posture, self.hand.n_joints), ("position", position, 3), ("quaternion", quaternion, 4)):
            if a.shape != (B, width):
                raise ValueError(f"execute: {name} must be [{B}, {width}], got {list(a.shape)}")
        out = ExecutionResult(np.zeros(B, bool), np.zeros(B), np.zeros(B), np.zeros((B, self.hand.n_joints)), 0,
                              np.zeros(B), np.zeros((B, len(self.hand.digits) + 1), bool), np.full(B, np.inf))
        for start in range(0, B, self.cfg.chunk):
            idx = np.arange(start, min(B, start + self.cfg.chunk))
            self._chunk(idx, objects, posture, position, quaternion, out)
        return out

    def _controls(self, scene, start_ctrl: np.ndarray, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Close ramp [n_close, nu] and shake [n_shake, nu] controls for one grasp."""
        n_close, n_shake = self._steps(self.cfg.close_time), self._steps(self.cfg.shake_time)
        ramp = np.linspace(0.0, 1.0, n_close)[:, None]
        close = start_ctrl + ramp * (ctrl - start_ctrl)
        shake = np.repeat(ctrl[None], n_shake, axis=0)
        t = np.arange(n_shake) * self.dt
        wave = self.cfg.shake_amplitude * np.sin(2 * np.pi * self.cfg.shake_frequency * t)
        half = n_shake // 2
        x_act, y_act = scene.mount_actuator_ids[0], scene.mount_actuator_ids[1]
        shake[:half, x_act] = wave[:half]   # along the fingers (forward-back)
        shake[half:, y_act] = wave[half:]   # across the palm (left-right)
        return close, shake

    def _chunk(self, idx, objects, posture, position, quaternion, out) -> None:
        pairs = [self.scene_for(objects[i]) for i in idx]
        scenes = [p[0] for p in pairs]
        models, closing = [s.model for s in scenes], [p[1] for p in pairs]
        states, close, shake, hold = [], [], [], []
        data = self.probe(models[0])
        targets = self.hand.apply_coupling(torch.as_tensor(posture[idx])).numpy()
        for s, i, target in zip(scenes, idx, targets):
            start = self._start(s, data, target, position[i], quaternion[i])
            out.start_penetration[i] = self._penetration(s, data)
            states.append(self.state_of(s.model, data))
            ctrl = s.posture_to_ctrl(target)
            c, sh = self._controls(s, s.posture_to_ctrl(start), ctrl)
            close.append(c), shake.append(sh), hold.append(ctrl)
        state = np.stack(states)
        state = self.rollout(closing, state, np.stack(close), len(close[0]))
        for k, i in enumerate(idx):
            s = scenes[k]
            digit = self._digit_of_geom(s)
            touching = touching_geoms(s, self.load(s.model, state[k])) & digit.keys()
            out.close_digits[i, [digit[g] for g in touching]] = True
        state = self.rollout(closing, state, np.stack(shake), len(shake[0]))
        steps = len(idx) * (len(close[0]) + len(shake[0]))
        # Object pose relative to the (translating, non-rotating) mount, from qpos in the state.
        s0 = scenes[0]
        q0 = 1 + s0.object_qpos_adr[:3]
        m0 = 1 + s0.mount_qpos_adr
        rel = lambda st: st[:, q0] - st[:, m0]
        for k, i in enumerate(idx):
            s = scenes[k]
            data = self.load(s.model, state[k], collisions=False)
            tips = data.site_xpos[s.fingertip_site_ids[self._tips]]
            out.object_grasp_size[i] = np.linalg.norm(tips[0] - tips[1])
            out.measured_posture[i] = data.qpos[s.hand_qpos_adr]
        origin = rel(state)
        drift = np.zeros(len(idx))
        alive = np.arange(len(idx))
        hold_ctrl = np.stack(hold)[:, None, :]
        n_hold, n_seg = self._steps(self.cfg.hold_time), self._steps(self.cfg.segment_time)
        if not self.cfg.early_stop:
            n_seg = n_hold
        done = 0
        while done < n_hold and len(alive):
            n = min(n_seg, n_hold - done)
            state[alive] = self.rollout([models[k] for k in alive], state[alive], hold_ctrl[alive], n)
            steps += len(alive) * n
            done += n
            drift[alive] = np.maximum(drift[alive], np.linalg.norm(rel(state[alive]) - origin[alive], axis=1))
            out.drop_time[idx[alive[drift[alive] >= self.cfg.max_drift]]] = done * self.dt
            alive = alive[drift[alive] < self.cfg.max_drift]
        for k in alive:
            s = scenes[k]
            data = self.load(s.model, state[k])
            if touching_geoms(s, data) & set(s.hand_geom_ids.tolist()):
                out.held[idx[k]] = True
        out.drift[idx] = drift
        out.steps += steps
