"""Hold: keep a grasped prop where the grasp put it, relative to the palm.

The first composer task. It starts in a grasp (posture + object pose in the hand frame, from
config or a synthesized dataset) and the action is the target posture of the actuated joints, so
it measures grasp stability and is a base for the regrasping and RL tasks.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import torch
from tasks.grasp_task import GraspSceneTask
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions


class HoldTask(GraspSceneTask):
    """Reward = minus the object's drift (m) from its start position in the hand frame.

    The episode terminates (discount 0) once the object is ``fall_distance`` below its start
    height in the world. ``posture`` maps joint names to angles (others 0, couplings applied);
    ``object_pos`` defaults to midway between the ``grasp_size_tips`` at that posture;
    ``object_quat`` belongs to the grasp, so it has no default. Each episode shifts the start
    position by up to ``position_noise`` (m) per axis.
    """

    def __init__(self, hand: HandSpec, obj: ObjectSpec | str, physics: PhysicsOptions, *,
                 objects: ObjectSet | None = None, mount: str = "fixed",
                 posture: Mapping[str, float] | None = None,
                 object_pos: Sequence[float] | None = None, object_quat: Sequence[float],
                 position_noise: float = 0.001, n_substeps: int = 10, fall_distance: float = 0.05,
                 condim: int = 4):
        super().__init__(hand, obj, physics, objects=objects, mount=mount, condim=condim,
                         n_substeps=n_substeps, fall_distance=fall_distance)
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
        self._start_pos = self._object_pos

    @property
    def posture(self) -> np.ndarray:
        """The grasp posture [n_joints] each episode starts in."""
        return self._posture

    def initialize_episode(self, physics, random_state):
        noise = random_state.uniform(-self._position_noise, self._position_noise, 3)
        self._start_pos = self._object_pos + noise
        self._scene.set_state(physics.data.ptr, self._posture, self._start_pos, self._object_quat)
        self._start_z = self._scene.hand_to_world(self._start_pos)[0][2]

    def before_step(self, physics, action, random_state):
        physics.bind(self._hand.actuators).ctrl = action

    def get_reward(self, physics):
        return -float(np.linalg.norm(self._object_pose(physics)[0] - self._start_pos))
