"""Batched physics of the regrasp protocol with ``mujoco.rollout``: settle start grasps, execute
trajectories, test the hold.

All executions of one object share one compiled scene; each run's friction perturbation is a model
copy (same size signature, so a batch mixes them in one rollout call). Rollout is open-loop, which
is exactly a precomputed schedule of position targets. State buffers are preallocated per phase
length and reused, so memory stays at ``chunk x steps x nstate`` doubles.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.sim.rollouts import RolloutOwner, weightless
from tensorsyn.sim.scene import build_grasp_scene
from tensorsyn.regrasp.protocol import HoldOutcome, RegraspConfig, StartPerturbation, hold_outcome, scale_friction

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass
class World:
    """One run's perturbed model and its gravity-free copy (the closing phase)."""

    model: mujoco.MjModel
    weightless: mujoco.MjModel


@dataclass
class Settled:
    """Start grasps after the settle phase: the states trajectories start from and the reference poses."""

    state: np.ndarray       # [S, nstate]
    pos: np.ndarray         # [S, 3] object pose in the hand frame at the end of the settle
    quat: np.ndarray        # [S, 4]
    outcome: list[HoldOutcome]  # the held test in the start grasp's type (close end -> settle end)

    @property
    def held(self) -> np.ndarray:
        return np.array([o.success for o in self.outcome], dtype=bool)


class RegraspExecutor(RolloutOwner):
    """Runs the regrasp protocol for batches of executions on ``nthread`` rollout threads."""

    def __init__(self, hand: HandSpec, obj: ObjectSpec, physics: PhysicsOptions, cfg: RegraspConfig,
                 hand_quat=(0.5, 0.5, 0.5, 0.5), *, nthread: int = 2, chunk: int = 120, scene_builder=None):
        if scene_builder is None:
            scene_builder = build_grasp_scene  # the world the composer tasks use too

        self.cfg, self.chunk, self.dt = cfg, int(chunk), physics.timestep
        self.scene = scene_builder(hand, obj, physics, "fixed", ((0.0, 0.0, 0.0), hand_quat))
        self._base_friction = self.scene.model.geom_friction.copy()
        super().__init__(nthread)
        self._datas = [mujoco.MjData(self.scene.model) for _ in range(nthread)]
        self._probe = mujoco.MjData(self.scene.model)
        self._buffers: dict[int, np.ndarray] = {}
        self.nstate = mujoco.mj_stateSize(self.scene.model, _FULL)

    def world(self, perturbation: StartPerturbation) -> World:
        model = copy.copy(self.scene.model)
        scale_friction(model, self._base_friction, perturbation.friction_scale)
        return World(model, weightless(model))

    def settle(self, worlds: list[World], perturbations: list[StartPerturbation], posture: np.ndarray,
               command: np.ndarray, pos: np.ndarray, quat: np.ndarray, grasp_types: list[str]) -> Settled:
        """Put each start grasp (qpos ``posture``, targets ``command``, object at its perturbed pose),
        press with gravity off for ``close_time``, hold with gravity on for ``settle_time``."""
        S = len(worlds)
        state = np.empty((S, self.nstate))
        for k in range(S):
            p, q = perturbations[k].object_pose(pos[k], quat[k])
            self.scene.set_state(self._probe, posture[k], p, q)
            self._probe.ctrl[:] = self.scene.posture_to_ctrl(command[k])
            mujoco.mj_forward(self.scene.model, self._probe)
            mujoco.mj_getState(self.scene.model, self._probe, state[k], _FULL)
        control = self.scene.posture_to_ctrl(np.asarray(command))[:, None, :]
        state = self._rollout([w.weightless for w in worlds], state, control, self.cfg.steps(self.cfg.close_time, self.dt))
        ref = [self._pose(worlds[k].model, state[k]) for k in range(S)]
        state = self._rollout([w.model for w in worlds], state, control, self.cfg.steps(self.cfg.settle_time, self.dt))
        outcome = [self._outcome(worlds[k].model, state[k], *ref[k], [grasp_types[k]]) for k in range(S)]
        final = [self._pose(worlds[k].model, state[k]) for k in range(S)]
        return Settled(state, np.stack([f[0] for f in final]), np.stack([f[1] for f in final]), outcome)

    def execute(self, worlds: list[World], state: np.ndarray, ref_pos: np.ndarray, ref_quat: np.ndarray,
                control: np.ndarray) -> list[HoldOutcome]:
        """Run ``control`` [B, nstep, nu] from ``state`` [B, nstate]; the held test (any pinch)
        against the reference poses at the end."""
        out = []
        for start in range(0, len(worlds), self.chunk):
            sl = slice(start, start + self.chunk)
            final = self._rollout([w.model for w in worlds[sl]], state[sl], control[sl], control.shape[1])
            out += [self._outcome(w.model, s, p, q) for w, s, p, q in zip(worlds[sl], final, ref_pos[sl], ref_quat[sl])]
        return out

    def _rollout(self, models, state, control, nstep: int) -> np.ndarray:
        """Final states [B, nstate] after ``nstep`` steps (chunked; outputs in a reused buffer)."""
        finals = []
        for start in range(0, len(models), self.chunk):
            sl = slice(start, start + self.chunk)
            n = len(models[sl])
            if nstep not in self._buffers:
                self._buffers[nstep] = np.empty((self.chunk, nstep, self.nstate))
            buf = self._buffers[nstep][:n]
            self._runner.rollout(models[sl], self._datas, np.ascontiguousarray(state[sl]),
                                 np.ascontiguousarray(np.broadcast_to(control[sl], (n, nstep, control.shape[-1]))),
                                 nstep=nstep, state=buf)
            finals.append(buf[:, -1].copy())
        return np.concatenate(finals)

    def _load(self, model, state) -> mujoco.MjData:
        mujoco.mj_setState(model, self._probe, state, _FULL)
        mujoco.mj_forward(model, self._probe)
        return self._probe

    def _pose(self, model, state):
        p, q = self.scene.object_pose_in_hand(self._load(model, state))
        return p.copy(), q.copy()

    def _outcome(self, model, state, ref_pos, ref_quat, grasp_types=None) -> HoldOutcome:
        return hold_outcome(self.scene, self._load(model, state), ref_pos, ref_quat, self.cfg, grasp_types)
