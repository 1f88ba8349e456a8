"""The common base of composer tasks on one grasp scene: a hand holding one prop."""

from __future__ import annotations

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable
from dm_env import specs

from tensorsyn.sim.scene import build_grasp_scene
from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions


class GraspSceneTask(composer.Task):
    """World, observables (hand joints and fingertips, object pose in the hand frame), actuator
    action spec and the fall termination shared by the hold and regrasp tasks.

    Subclasses set ``_start_z`` (the object's world height at the episode start) in
    ``initialize_episode``; the episode ends (discount 0) once the object is ``fall_distance`` below it.
    """

    def __init__(self, hand: HandSpec, obj: ObjectSpec | str, physics: PhysicsOptions, *, objects: ObjectSet | None,
                 mount: str, condim: int, n_substeps: int, fall_distance: float):
        if isinstance(obj, str):
            if objects is None:
                raise ValueError(f"object {obj!r} given by name: pass `objects` too")
            obj = objects[obj]
        self._scene = build_grasp_scene(hand, obj, physics, mount, condim=condim)  # at hand.world_quat
        self._hand = self._scene.hand_entity
        self._fall_distance = fall_distance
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

    def _fallen(self, physics) -> bool:
        return physics.data.xpos[self._scene.object_body_id, 2] < self._start_z - self._fall_distance

    def should_terminate_episode(self, physics):
        return self._fallen(physics)

    def get_discount(self, physics):
        return 0.0 if self._fallen(physics) else 1.0
