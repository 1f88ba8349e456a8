"""The batched physics executor that every physics check builds on (dataset verification, 6-DoF
grasp execution, regrasp execution).

One persistent ``mujoco.rollout.Rollout`` on ``nthread`` threads, one compiled grasp scene per
object (and its gravity-off copy), reusable trajectory buffers, and the full-physics state
conversions. Each check adds only its phases (what to command, for how long, what counts as held).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from mujoco import rollout

from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.sim.scene import GraspScene, build_grasp_scene

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
CTRL = mujoco.mjtState.mjSTATE_CTRL.value
CTRL_AND_FORCES = CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED.value


def weightless(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` with gravity off. Gravity is a model option, not state, so a rollout's
    gravity-off phase (fingers closing on a floating object) needs its own model (docs/simulation.md)."""
    out = copy.copy(model)
    out.opt.gravity[:] = 0.0
    return out


class BatchedPhysics:
    """Scene cache + rollout plumbing shared by the physics checks; ``close()`` it, or use it as a
    context manager.

    Scenes come from :func:`~tensorsyn.sim.scene.build_grasp_scene` (the world the composer tasks
    use too); ``mount``/``hand_pose`` say how every scene of this executor holds the hand (``hand_pose``
    None: at the origin, turned by ``hand.world_quat``).
    """

    def __init__(self, hand: HandSpec, physics: PhysicsOptions, *, nthread: int, mount: str = "fixed",
                 hand_pose=None):
        self.hand, self.physics, self.nthread = hand, physics, int(nthread)
        self.dt = physics.timestep
        self._mount, self._hand_pose = mount, hand_pose
        self._scenes: dict[str, tuple[GraspScene, mujoco.MjModel]] = {}
        self._runner = rollout.Rollout(nthread=self.nthread)
        self._datas: list[mujoco.MjData] | None = None
        self._probes: dict[tuple, mujoco.MjData] = {}
        self._buffers: dict[tuple, np.ndarray] = {}

    def close(self) -> None:
        self._runner.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def scene_for(self, obj: ObjectSpec) -> tuple[GraspScene, mujoco.MjModel]:
        """(grasp scene for ``obj``, its model with gravity off), compiled once per object."""
        if obj.name not in self._scenes:
            scene = build_grasp_scene(self.hand, obj, self.physics, self._mount, self._hand_pose)
            self._scenes[obj.name] = (scene, weightless(scene.model))
        return self._scenes[obj.name]

    def probe(self, model: mujoco.MjModel) -> mujoco.MjData:
        """A scratch ``MjData`` for ``model``, shared by models of the same sizes (an object variant or a
        friction-perturbed copy of one scene)."""
        key = (model.nq, model.nv, model.nu, model.na, model.nbody, model.ngeom, model.nmocap, model.nconmax)
        if key not in self._probes:
            self._probes[key] = mujoco.MjData(model)
        return self._probes[key]

    def state_of(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        out = np.empty(mujoco.mj_stateSize(model, FULL))
        mujoco.mj_getState(model, data, out, FULL)
        return out

    def load(self, model: mujoco.MjModel, state: np.ndarray, collisions: bool = True) -> mujoco.MjData:
        """The probe of ``model`` at ``state``, with ``mj_forward`` (contacts) or only kinematics."""
        data = self.probe(model)
        mujoco.mj_setState(model, data, state, FULL)
        (mujoco.mj_forward if collisions else mujoco.mj_kinematics)(model, data)
        return data

    def rollout(self, models, state: np.ndarray, control: np.ndarray, nstep: int, *, segment: int | None = None,
                chunk: int | None = None, control_spec: int = CTRL) -> np.ndarray:
        """Final states [B, nstate] after ``nstep`` steps from ``state`` [B, nstate] under ``control``
        [B, nstep or 1, ncontrol], in rollout calls of at most ``segment`` steps and ``chunk`` worlds.
        ``control_spec``: what a control row holds (``CTRL``, or ``CTRL_AND_FORCES``: ctrl then
        ``xfrc_applied`` [nbody * 6], external forces and torques on bodies)."""
        if self._datas is None:
            self._datas = [mujoco.MjData(models[0]) for _ in range(self.nthread)]
        B, segment, chunk = len(models), segment or nstep, chunk or len(models)
        done = 0
        while done < nstep:
            n = min(segment, nstep - done)
            ctrl = control if control.shape[1] == 1 else control[:, done:done + n]
            finals = []
            for start in range(0, B, chunk):
                sl = slice(start, start + chunk)
                m = len(models[sl])
                buf = self._buffers.setdefault((m, n), np.empty((m, n, state.shape[1])))
                self._runner.rollout(models[sl], self._datas, np.ascontiguousarray(state[sl]),
                                     np.ascontiguousarray(np.broadcast_to(ctrl[sl], (m, n, ctrl.shape[-1]))),
                                     nstep=n, state=buf, control_spec=control_spec)
                finals.append(buf[:, -1].copy())
            state = np.concatenate(finals)
            done += n
        return state
