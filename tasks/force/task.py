"""The manipulation experiments of thesis 4.3.3 as composer tasks: a hand on a wrist follows a
pre-recorded waypoint trajectory while the force controller (outside the task) drives its fingers.

Experiments (:class:`~tasks.force.experiment.ForceExperiment`, ``conf/force_experiment/*.yaml``): pick
and place (tripod, every household prop), pick a chips can, rotate 90 degrees about the grasp axis and
place it on a box, the same then hand it to a simulated person (:class:`tasks.force.person.Person`: an
external wrench from below, pushing up), pinch a foam brick, turn it 180 degrees about the vertical and
hand it over, and a cup held in the air whose mass grows addition by addition (``coin_mass`` each,
poured in smoothly over ``pour`` seconds) before it is handed back: three handfuls of coins (``coins``,
the thesis' Figure 4.9) or 25 coins to over half a kilogram (``mass_growth``).

Props start where the hand can close on them (the experiment's ``start`` and ``ending``,
:mod:`~tasks.force.modes`): on a support (a box wider than the prop) or in the person's hand; the
place support is as wide. Each episode perturbs the prop's sliding friction by a factor in
[1 - ``friction_jitter``, 1 + ``friction_jitter``] (the environment's random state, i.e. the seed),
and the sensors add their noise.

The task composes small parts: :mod:`~tasks.force.seating` (where the prop sits for the grasp),
:mod:`~tasks.force.waypoints` (the wrist's plan), :mod:`~tasks.force.wrist` (what carries the hand:
the welded free wrist or an arm, chosen in ``conf/force.yaml`` ``task.wrist``), :mod:`~tasks.force.payload` (the coins'
mass) and :mod:`~tasks.force.scoring` (what the driver reads); it keeps the composer hooks. It knows
nothing about the controller: the action is the hand's actuator targets, and the driver
(:mod:`tensorsyn.control.experiment`, through :class:`tensorsyn.control.world.ForceWorld`) calls
:meth:`ForceTask.pause` while releasing (the arm stops, thesis 4.2.3) and :meth:`ForceTask.retreat`
once the object is free.
"""

from __future__ import annotations

from typing import Callable

import mujoco
import numpy as np
import torch
from dm_control import composer
from dm_control.composer.observation import observable
from dm_env import specs

from tasks.force import scoring, seating, waypoints
from tasks.force.experiment import ForceExperiment
from tasks.force.payload import Payload
from tasks.force.person import Person
from tasks.force.sensors import FingertipForceSensors
from tasks.force.waypoints import WristTrajectory
from tasks.force.wrist import ArmWrist, WeldedWrist
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import matrix_to_quat
from tensorsyn.sim.arena import GraspArena
from tensorsyn.sim.scene import build_grasp_scene


class ForceTask(composer.Task):
    """Hand on a wrist, one prop, a table (floor at z = 0), optionally a box, a simulated person.

    Call :meth:`set_grasp` with a recorded grasp before each reset: the prop rests on its support in
    the pose that puts the wrist highest above it, and the wrist holds it at the recorded pose.
    Observables: ``fingertip_force`` [n_tips, 3] (sensor frames, noisy), ``fingertip_rotation``.

    With ``touch_only_grasp_fingers`` the prop collides with the world and with the distal segments
    (the sensed fingertips) of the fingers the grasp type uses, nothing else of the hand: a
    precision grasp held only at the sensors. Otherwise the decoded postures (learnt on the
    dataset's objects) press the props with middle segments, palm or resting fingers, forces the
    fingertip sensors cannot see, and the resting fingers jam against the props.

    Parts, each built by Hydra (``conf/force.yaml`` ``task``): ``sensor`` a partial
    :class:`~tasks.force.sensors.FingertipForceSensors` (completed with the compiled model),
    ``person`` a partial :class:`~tasks.force.person.Person`, ``wrist`` a partial
    :class:`~tasks.force.wrist.WeldedWrist` or :class:`~tasks.force.wrist.ArmWrist` (:func:`tasks.force.wrist.mount`).
    """

    def __init__(self, hand: HandSpec, obj: ObjectSpec, experiment: ForceExperiment, physics: PhysicsOptions, *,
                 sensor: Callable[..., FingertipForceSensors], person: Callable[[], Person], wrist: Callable[[], WeldedWrist | ArmWrist],
                 control_timestep: float, condim: int, support_margin: float, friction_jitter: float):
        if support_margin < 0 or not 0 <= friction_jitter < 1:
            raise ValueError(f"support_margin={support_margin} must be >= 0 and friction_jitter={friction_jitter} in [0, 1)")
        self.friction_jitter = float(friction_jitter)
        self.experiment, self.obj, self.wrist = experiment, obj, wrist()
        arena = GraspArena(floor_z=0.0)
        place = np.asarray(experiment.place_offset, dtype=float)
        # wider than the prop in every resting pose; a shelf only the prop touches (collision bit 4): the
        # recorded grasps come from free dataset objects and some put the thumb below the prop's base
        half = max(obj.size) + support_margin
        for name, xy, height in (("pick_support", (0.0, 0.0), experiment.start.support_height),
                                 ("place_support", place[:2], experiment.ending.support_height)):
            if height > 0:
                arena.mjcf_model.worldbody.add("geom", name=name, type="box", size=[half, half, height / 2],
                                               pos=[xy[0], xy[1], height / 2], rgba=[0.55, 0.45, 0.35, 1],
                                               contype=4, conaffinity=4)
        arena.add_camera("side", (0.45, 0.08, 0.3), (0.0, 0.08, 0.1))
        hand_entity = self.wrist.attach(arena, hand)
        self.scene = build_grasp_scene(hand, obj, physics, self.wrist.mount, ((0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0)),
                                       condim=condim, arena=arena, hand_entity=hand_entity)
        self.scene.prop.geom.priority = 1  # contacts use the prop's friction, not max(hand, prop)
        prefix = self.scene.hand_entity.mount_body.full_identifier[:-len(hand.root_body)]
        self.sensors = sensor(self.scene.model, hand, body_prefix=prefix)
        self.grasp_tips = seating.grasp_tips(hand, experiment.grasp_type, self.sensors.tips)
        self._kinematics = HandKinematics(hand)
        self._capsules = seating.grasp_capsules(self.scene.model, hand, experiment.grasp_type, self.sensors.tips,
                                                self.grasp_tips, prefix, self._kinematics)
        self.person = person()
        n_sub = int(round(control_timestep / physics.timestep))
        if n_sub < 1 or abs(n_sub * physics.timestep - control_timestep) > 1e-9:
            raise ValueError(f"control_timestep={control_timestep} must be a multiple of physics.timestep={physics.timestep}")
        self.set_timesteps(control_timestep=control_timestep, physics_timestep=physics.timestep)
        self._n_sub = n_sub
        self.payload = Payload(self.scene.model, self.scene.object_body_id, self.scene.object_dof_adr)
        self._random = np.random.RandomState(0)
        self._reading = None
        self._grasp = None
        self.trajectory: WristTrajectory | None = None
        self._tau, self._paused, self._time = 0.0, False, 0.0
        self.place_target = None

        def force(physics):
            self._reading = self.sensors.read(physics.data.ptr, self._random)
            return self._reading[0]

        self._task_observables = {
            "fingertip_force": observable.Generic(force, update_interval=n_sub),
            "fingertip_rotation": observable.Generic(lambda p: self._reading[1] if self._reading is not None
                                                     else self.sensors.world_rotations(p.data.ptr), update_interval=n_sub),
        }
        for obs in self._task_observables.values():
            obs.enabled = True

    # ---- episode set-up -------------------------------------------------------------------------
    @property
    def root_entity(self):
        return self.scene.arena

    @property
    def task_observables(self):
        return self._task_observables

    @property
    def n_substeps(self) -> int:
        return self._n_sub

    def set_grasp(self, posture: torch.Tensor, grasp_type: str, obj_quat, start_posture: torch.Tensor) -> None:
        """The grasp of the next episode: ``posture``, where the fingers meet the object, and the
        object's recorded orientation in the hand frame (dataset); the object is seated by
        :func:`~tasks.force.seating.placement`. The joints start at ``start_posture`` (the open
        pre-grasp), at rest: starting from the flat hand, the fingers swept through the prop on their
        way there and knocked light props away."""
        self._start_posture = start_posture.double().numpy()
        self._tip_segments = seating.capsule_segments(self._kinematics, self._capsules, posture)
        self._grasp = seating.placement(self.scene.hand, self.obj, self._tip_segments, posture, grasp_type, obj_quat)

    def squeeze_misalignment(self, posture: torch.Tensor, grasp_type: str, obj_quat) -> float:
        """:func:`tasks.force.seating.squeeze_misalignment` of this task's prop and grasp fingertips."""
        return seating.squeeze_misalignment(self.scene.hand, self.obj, self._kinematics, self._capsules, posture, grasp_type, obj_quat)

    def _plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Pre-record the wrist waypoints; returns the object's start position and rotation (world)."""
        obj_rot, rot0 = seating.resting_rotation(self.obj, self._grasp, self._tip_segments, self.experiment.grasp_type)
        self.trajectory, centre, self.place_target = waypoints.plan(self.experiment, self.obj, self._grasp, obj_rot, rot0)
        return centre, obj_rot

    def initialize_episode_mjcf(self, random_state):
        """The wrist's base (an arm's) placed for this episode's waypoints (:meth:`ArmWrist.place_base`)."""
        if self._grasp is not None:
            self._plan()
            self.wrist.place_base(self.root_entity.mjcf_model, self.scene, self.trajectory, self._start_posture, self.open_time())

    def initialize_episode(self, physics, random_state):
        if self._grasp is None:
            raise RuntimeError("ForceTask.set_grasp(...) must be called before reset")
        self._random = random_state
        self._reading = None
        data, model = physics.data.ptr, physics.model.ptr
        self.payload.set(model, self.payload.mass0)  # undo the coins
        g = self.scene.object_geom_id
        model.geom_friction[g, 0] = self.obj.friction[0] * random_state.uniform(1 - self.friction_jitter, 1 + self.friction_jitter)
        centre, obj_rot = self._plan()
        pos, quat, _ = self.trajectory.pose(0.0)
        data.qpos[self.scene.hand_qpos_adr] = self._start_posture  # pre-shaped: no finger sweeps through the prop
        data.qvel[self.scene.hand_dof_adr] = 0.0
        self.wrist.reset(physics, self.scene, pos, quat)
        data.qpos[self.scene.object_qpos_adr] = np.concatenate([centre, matrix_to_quat(obj_rot)])
        data.qvel[self.scene.object_dof_adr] = 0.0
        data.ctrl[self.scene.actuator_ids] = self.scene.posture_to_ctrl(self._start_posture)[self.scene.actuator_ids]
        self._tau, self._paused, self._time = 0.0, False, 0.0
        self.person.reset()
        self.experiment.start.begin(self.person, centre)
        if self.experiment.touch_only_grasp_fingers:
            seating.restrict_contacts(model, g, model.body_rootid[self.sensors.body_ids[0]],
                                      {int(self.sensors.body_ids[i]) for i in self.grasp_tips})
        model.geom_contype[g] |= 4  # the supports' collision bit: only the prop has it
        model.geom_conaffinity[g] |= 4
        mujoco.mj_forward(model, data)

    # ---- driver hooks (tensorsyn.control.world.ForceWorld) --------------------------------------
    def pause(self, paused: bool) -> None:
        """Stop (or resume) the wrist on its trajectory: the arm halts while the hand releases."""
        self._paused = bool(paused)

    def retreat(self, physics) -> None:
        """The object is released: replace the rest of the trajectory by :func:`tasks.force.waypoints.retreat` from here."""
        push = self.sensors.world_forces(physics.data.ptr).sum(0)  # the prop pushes the fingertips still touching it this way
        self.trajectory = waypoints.retreat(self.experiment, *self.wrist.pose(physics, self.scene), push)
        self._tau, self._paused = 0.0, False

    @property
    def phase(self) -> str:
        return self.trajectory.pose(self._tau)[2]

    @property
    def clock(self) -> float:
        return self._tau

    @property
    def time(self) -> float:
        return self._time

    def open_time(self) -> float:
        """Trajectory time at which an open-loop hand opens (the recorded ``open`` segment)."""
        return self.trajectory.phase_start("open")

    def done(self) -> bool:
        return self._tau >= self.trajectory.duration

    def environment(self, seed: int) -> composer.Environment:
        """The composer environment the episode runs in.

        ``legacy_step=False``: dm-control's legacy step ends with a collision pass that rebuilds the
        contact list without recomputing contact forces, so forces read after a step (the fingertip
        sensors, the divergence check) were stale, NaN for new contacts and spikes of hundreds of
        newtons; the non-legacy step leaves contacts and their forces consistent.
        """
        return composer.Environment(self, random_state=seed, strip_singleton_obs_buffer_dim=True, legacy_step=False)

    @property
    def hand(self) -> HandSpec:
        return self.scene.hand

    @property
    def carried_phases(self) -> set[str]:
        return scoring.carried_phases(self.trajectory)

    def posture_to_ctrl(self, posture: np.ndarray) -> np.ndarray:
        """The hand action (actuator targets) holding ``posture`` [n_joints]."""
        return self.scene.posture_to_ctrl(posture)[self.scene.actuator_ids]

    def penetration(self, physics) -> float:
        return scoring.penetration(self.scene, physics.data.ptr)

    def measure(self, physics) -> dict[str, float | np.ndarray]:
        return scoring.measure(self.scene, self.sensors, self.grasp_tips, physics)

    def diverged(self, physics) -> bool:
        return scoring.diverged(physics.data.ptr)

    def on_target(self, let_go: np.ndarray, final: np.ndarray, place_tolerance: float, handover_tolerance: float) -> bool:
        return self.experiment.ending.on_target(self.place_target, self.person.target, let_go, final, place_tolerance,
                                                handover_tolerance)

    def tracking_error(self) -> dict[str, float]:
        """The wrist's extra row metrics (an arm's tracking error; none for the welded wrist)."""
        return self.wrist.tracking_error()

    # ---- physics hooks --------------------------------------------------------------------------
    def action_spec(self, physics):
        lo, hi = self.scene.ctrl_range.T
        return specs.BoundedArray(shape=lo.shape, dtype=np.float64, minimum=lo, maximum=hi, name="hand_ctrl")

    def before_step(self, physics, action, random_state):
        action = np.asarray(action, dtype=float)
        if not np.all(np.isfinite(action)):
            raise ValueError("ForceTask: the hand action has non-finite entries")
        physics.data.ctrl[self.scene.actuator_ids] = action

    def before_substep(self, physics, action, random_state):
        data, model, exp = physics.data.ptr, physics.model.ptr, self.experiment
        self._time += model.opt.timestep
        if not self._paused:
            self._tau += model.opt.timestep
        pos, quat, phase = self.trajectory.pose(self._tau)
        self.wrist.drive(physics, self.scene, pos, quat)
        b = self.scene.object_body_id
        if phase == "let_go":
            self.person.let_go(self._time)
        self.payload.pour(model, self.trajectory, self._tau, phase, exp.coin_mass, exp.durations["pour"])
        if phase == "handover" and not self.person.engaged and any(True for _ in scoring.hand_prop_contacts(self.scene, data)):
            self.person.engage(self._time, data.xpos[b].copy())  # takes it from the hand, not from the floor
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        data.xfrc_applied[b] = self.person.wrench(self._time, float(model.body_mass[b]), float(model.body_inertia[b].mean()),
                                                  model.opt.gravity, data.xpos[b], vel[3:], vel[:3])

    def get_reward(self, physics):
        return 0.0

    def should_terminate_episode(self, physics):
        return self.done()
