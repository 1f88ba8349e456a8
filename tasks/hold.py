"""Hold: keep a grasped prop where the grasp put it, relative to the palm.

The first composer task. It starts in a grasp (posture + object pose in the hand frame, from
config or a synthesized dataset) and the action is the target posture of the actuated joints, so
it measures grasp stability and is a base for the regrasping and RL tasks.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import torch
from dm_control import composer
from dm_control.composer.observation import observable
from dm_env import specs

from tasks.scene import IDENTITY, PALM_DOWN, build_grasp_scene
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions


class HoldTask(composer.Task):
    """Reward = minus the object's drift (m) from its start position in the hand frame.

    The episode terminates (discount 0) once the object is ``fall_distance`` below its start
    height in the world. ``posture`` maps joint names to angles (others 0, couplings applied);
    ``object_pos`` defaults to midway between the ``grasp_size_tips`` at that posture. Each
    episode shifts the start position by up to ``position_noise`` (m) per axis.
    """

    def __init__(self, hand: HandSpec, obj: ObjectSpec | str, physics: PhysicsOptions, *,
                 objects: ObjectSet | None = None, mount: str = "fixed",
                 hand_quat: Sequence[float] = PALM_DOWN, posture: Mapping[str, float] | None = None,
                 object_pos: Sequence[float] | None = None, object_quat: Sequence[float] = IDENTITY,
                 position_noise: float = 0.0, n_substeps: int = 10, fall_distance: float = 0.05,
                 condim: int = 4):
        if isinstance(obj, str):
            if objects is None:
                raise ValueError(f"object {obj!r} given by name: pass `objects` too")
            obj = objects[obj]
        self._scene = build_grasp_scene(hand, obj, physics, mount, ((0.0, 0.0, 0.0), hand_quat), condim=condim)
        self._hand = self._scene.hand_entity
        q = torch.zeros(hand.n_joints, dtype=torch.float64)
        for name, angle in dict(posture or {}).items():
            q[hand.joint_index(name)] = angle
        q = hand.apply_coupling(q)
        self._posture = q.numpy()
        if object_pos is None:
            tips = HandKinematics(hand).sites(q, [hand.fingertips[t] for t in hand.grasp_size_tips])
            object_pos = tips.mean(dim=0).numpy()
        self._object_pos = np.asarray(object_pos, dtype=float)
        self._object_quat = np.asarray(object_quat, dtype=float)
        self._position_noise = position_noise
        self._fall_distance = fall_distance
        self._start_pos = self._object_pos
        self._start_z = 0.0
        self.set_timesteps(control_timestep=n_substeps * physics.timestep, physics_timestep=physics.timestep)

        for name in ("joint_positions", "fingertip_positions"):
            getattr(self._hand.observables, name).enabled = True
        self._task_observables = {
            "object_position": observable.Generic(lambda p: self._object_pose(p)[0]),
            "object_orientation": observable.Generic(lambda p: self._object_pose(p)[1]),
        }
        for obs in self._task_observables.values():
            obs.enabled = True

    @property
    def scene(self):
        return self._scene

    @property
    def posture(self) -> np.ndarray:
        """The grasp posture [n_joints] each episode starts in."""
        return self._posture

    @property
    def root_entity(self):
        return self._scene.arena

    @property
    def task_observables(self):
        return self._task_observables

    def _object_pose(self, physics):
        return self._scene.object_pose_in_hand(physics.data.ptr)

    def action_spec(self, physics):
        lo, hi = self._scene.ctrl_range.T
        names = [a.full_identifier for a in self._hand.actuators]
        return specs.BoundedArray(shape=lo.shape, dtype=np.float64, minimum=lo, maximum=hi, name="\t".join(names))

    def initialize_episode(self, physics, random_state):
        noise = random_state.uniform(-self._position_noise, self._position_noise, 3)
        self._start_pos = self._object_pos + noise
        self._scene.set_state(physics.data.ptr, self._posture, self._start_pos, self._object_quat)
        self._start_z = self._scene.hand_to_world(self._start_pos)[0][2]

    def before_step(self, physics, action, random_state):
        physics.bind(self._hand.actuators).ctrl = action

    def _fallen(self, physics) -> bool:
        return physics.data.xpos[self._scene.object_body_id, 2] < self._start_z - self._fall_distance

    def get_reward(self, physics):
        return -float(np.linalg.norm(self._object_pose(physics)[0] - self._start_pos))

    def should_terminate_episode(self, physics):
        return self._fallen(physics)

    def get_discount(self, physics):
        return 0.0 if self._fallen(physics) else 1.0
