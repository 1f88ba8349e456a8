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
from tensorsyn.sim.rollouts import BatchedPhysics, weightless
from tensorsyn.regrasp.protocol import HoldOutcome, RegraspConfig, StartPerturbation, hold_outcome, scale_friction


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


class RegraspExecutor(BatchedPhysics):
    """Runs the regrasp protocol for batches of executions on ``nthread`` rollout threads."""

    def __init__(self, hand: HandSpec, obj: ObjectSpec, physics: PhysicsOptions, cfg: RegraspConfig,
                 *, nthread: int = 2, chunk: int = 120):
        super().__init__(hand, physics, nthread=nthread)  # the mount at hand.world_quat
        self.cfg, self.chunk = cfg, int(chunk)
        self.scene, _ = self.scene_for(obj)
        self._base_friction = self.scene.model.geom_friction.copy()

    def world(self, perturbation: StartPerturbation) -> World:
        model = copy.copy(self.scene.model)
        scale_friction(model, self._base_friction, perturbation.friction_scale)
        return World(model, weightless(model))

    def settle(self, worlds: list[World], perturbations: list[StartPerturbation], posture: np.ndarray,
               command: np.ndarray, pos: np.ndarray, quat: np.ndarray, grasp_types: list[str]) -> Settled:
        """Put each start grasp (qpos ``posture``, targets ``command``, object at its perturbed pose),
        press with gravity off for ``close_time``, hold with gravity on for ``settle_time``."""
        scene, probe = self.scene, self.probe(self.scene.model)
        state = []
        for k in range(len(worlds)):
            p, q = perturbations[k].object_pose(pos[k], quat[k])
            scene.set_state(probe, posture[k], p, q)
            probe.ctrl[:] = scene.posture_to_ctrl(command[k])
            mujoco.mj_forward(scene.model, probe)
            state.append(self.state_of(scene.model, probe))
        control = scene.posture_to_ctrl(np.asarray(command))[:, None, :]
        state = self.rollout([w.weightless for w in worlds], np.stack(state), control,
                             self.cfg.steps(self.cfg.close_time, self.dt), chunk=self.chunk)
        ref = [self._pose(w.model, s) for w, s in zip(worlds, state)]
        state = self.rollout([w.model for w in worlds], state, control, self.cfg.steps(self.cfg.settle_time, self.dt),
                             chunk=self.chunk)
        outcome = [self._outcome(w.model, s, *r, [t]) for w, s, r, t in zip(worlds, state, ref, grasp_types)]
        final = [self._pose(w.model, s) for w, s in zip(worlds, state)]
        return Settled(state, np.stack([f[0] for f in final]), np.stack([f[1] for f in final]), outcome)

    def execute(self, worlds: list[World], state: np.ndarray, ref_pos: np.ndarray, ref_quat: np.ndarray,
                control: np.ndarray) -> list[HoldOutcome]:
        """Run ``control`` [B, nstep, nu] from ``state`` [B, nstate]; the held test (any pinch)
        against the reference poses at the end."""
        final = self.rollout([w.model for w in worlds], state, control, control.shape[1], chunk=self.chunk)
        return [self._outcome(w.model, s, p, q) for w, s, p, q in zip(worlds, final, ref_pos, ref_quat)]

    def _pose(self, model, state):
        return self.scene.object_pose_in_hand(self.load(model, state))

    def _outcome(self, model, state, ref_pos, ref_quat, grasp_types=None) -> HoldOutcome:
        return hold_outcome(self.scene, self.load(model, state), ref_pos, ref_quat, self.cfg, grasp_types)
