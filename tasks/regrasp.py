"""Regrasp: a fixed-base hand holds an object in a start grasp and follows waypoints to a new one.

The composer view of the protocol in ``tensorsyn.regrasp.protocol`` (the batched experiment runs
the same protocol with ``mujoco.rollout``): each episode perturbs friction and the object's start
pose, settles the start grasp (gravity off while the actuators press, then gravity on), and then
each action is the next waypoint's actuator targets, reached by a linear ramp over the control
step (``steps_per_waypoint`` physics steps) with Gaussian actuator noise. Reward 1 while the object
is held (pinched between fingertip segments and within the drift limits of its settled pose
relative to the palm), else 0; the episode terminates once it has fallen.
"""

from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np
from tasks.grasp_task import GraspSceneTask
from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.regrasp.experiment import start_posture
from tensorsyn.regrasp.grasps import select_grasps
from tensorsyn.regrasp.protocol import HoldOutcome, RegraspConfig, StartPerturbation, hold_outcome, scale_friction


class RegraspTask(GraspSceneTask):
    """Start grasp: ``posture`` (joint angles the hand is placed at), ``command`` (the actuator
    targets that hold it; default ``posture``), the object pose in the hand frame and its
    ``grasp_type``. ``start_held`` tells whether the start grasp survived the settle phase."""

    def __init__(self, hand: HandSpec, obj: ObjectSpec | str, physics: PhysicsOptions, *,
                 posture: Sequence[float], object_pos: Sequence[float], object_quat: Sequence[float],
                 grasp_type: str, command: Sequence[float] | None = None, objects: ObjectSet | None = None,
                 protocol: RegraspConfig | None = None,
                 fall_distance: float = 0.05, condim: int = 4):
        if grasp_type not in hand.grasp_type_specs:
            raise ValueError(f"grasp_type={grasp_type!r}: hand {hand.name!r} has {hand.grasp_type_names}")
        self._cfg = protocol or RegraspConfig()
        super().__init__(hand, obj, physics, objects=objects, mount="fixed", condim=condim,
                         n_substeps=self._cfg.steps_per_waypoint, fall_distance=fall_distance)
        self._posture = self._check_posture("posture", posture, hand)
        self._command = self._posture if command is None else self._check_posture("command", command, hand)
        self._object_pos, self._object_quat = np.asarray(object_pos, float), np.asarray(object_quat, float)
        self._grasp_type = grasp_type
        self._base_friction = self._scene.model.geom_friction.copy()
        self._dt = physics.timestep
        self._ref = (self._object_pos, self._object_quat)
        self._start_outcome: HoldOutcome | None = None
        self._episode_seed: int | None = None
        self._from = self._to = self.start_ctrl
        self._substep = 0

    @staticmethod
    def _check_posture(name, value, hand) -> np.ndarray:
        value = np.asarray(value, dtype=float)
        if value.shape != (hand.n_joints,):
            raise ValueError(f"{name}: expected {hand.n_joints} joint angles of hand {hand.name!r}, got shape {value.shape}")
        return value

    @property
    def start_ctrl(self) -> np.ndarray:
        """The actuator targets of the start grasp: an action that keeps it."""
        return self._scene.posture_to_ctrl(self._command)[self._scene.actuator_ids]

    @property
    def start_held(self) -> bool:
        """Whether this episode's start grasp held during the settle phase (else: exclude it)."""
        return bool(self._start_outcome and self._start_outcome.success)

    @property
    def episode_seed(self) -> int | None:
        """The seed of this episode's friction and start-pose perturbation."""
        return self._episode_seed

    def initialize_episode(self, physics, random_state):
        model, data, scene, cfg = physics.model.ptr, physics.data.ptr, self._scene, self._cfg
        self._episode_seed = int(random_state.randint(0, 2**62, dtype=np.int64))
        pert = StartPerturbation.sample(self._episode_seed, cfg)
        scale_friction(model, self._base_friction, pert.friction_scale)
        pos, quat = pert.object_pose(self._object_pos, self._object_quat)
        scene.set_state(data, self._posture, pos, quat)
        data.ctrl[:] = scene.posture_to_ctrl(self._command)
        gravity = model.opt.gravity.copy()
        model.opt.gravity[:] = 0.0
        try:
            mujoco.mj_step(model, data, cfg.steps(cfg.close_time, self._dt))
        finally:
            model.opt.gravity[:] = gravity
        mujoco.mj_kinematics(model, data)
        ref = tuple(v.copy() for v in scene.object_pose_in_hand(data))
        mujoco.mj_step(model, data, cfg.steps(cfg.settle_time, self._dt))
        mujoco.mj_forward(model, data)
        self._start_outcome = hold_outcome(scene, data, *ref, cfg, [self._grasp_type])
        self._ref = tuple(v.copy() for v in scene.object_pose_in_hand(data))
        self._start_z = data.xpos[scene.object_body_id, 2]
        self._from = self._to = self.start_ctrl
        data.time = 0.0  # the episode (and its time limit) starts once the grasp has settled

    def before_step(self, physics, action, random_state):
        lo, hi = self._scene.ctrl_range.T
        noise = random_state.normal(0.0, self._cfg.actuator_noise, len(lo))
        self._to = np.clip(np.asarray(action, dtype=float) + noise, lo, hi)
        self._substep = 0

    def before_substep(self, physics, action, random_state):
        self._substep += 1
        w = self._substep / self._cfg.steps_per_waypoint
        physics.bind(self._hand.actuators).ctrl = self._from + w * (self._to - self._from)

    def after_step(self, physics, random_state):
        self._from = self._to

    def outcome(self, physics) -> HoldOutcome:
        """The held test now, against the settled pose."""
        mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
        return hold_outcome(self._scene, physics.data.ptr, *self._ref, self._cfg)

    def get_reward(self, physics):
        return 1.0 if self.outcome(physics).success else 0.0


def dataset_regrasp_task(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, *, obj: str, side: str,
                         grasp_index: int, n_grasps: int = 16, dataset: str | None = None, **kwargs) -> RegraspTask:
    """A :class:`RegraspTask` starting in grasp ``grasp_index`` of the experiment's selection
    (``tensorsyn.regrasp.select_grasps``) from the dataset (default: the bundled one)."""
    td, manifest = load_dataset(dataset or bundled_dataset_path(hand.name), hand)
    rows = select_grasps(td, manifest, obj, side, n_grasps)
    if not 0 <= grasp_index < len(rows):
        raise ValueError(f"grasp_index={grasp_index}: expected 0..{len(rows) - 1}")
    g = td[int(rows[grasp_index])]
    return RegraspTask(hand, objects[obj], physics, posture=start_posture(g).double().numpy(),
                       command=g[schema.POSTURE].double().numpy(), object_pos=g[schema.POSITION].double().numpy(),
                       object_quat=g[schema.ROTATION].double().numpy(),
                       grasp_type=schema.decode(g[schema.GRASP_TYPE], hand.grasp_type_names)[0], objects=objects, **kwargs)
