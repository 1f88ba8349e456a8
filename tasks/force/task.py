"""The manipulation experiments of thesis 4.3.3 as composer tasks: a hand on a mocap wrist follows a
pre-recorded waypoint trajectory (``robot``: None, a free wrist welded to a mocap target, or the
Kinova Jaco with the hand at its wrist, its end effector following the waypoints) while the force
controller (outside the task) drives its fingers.

Experiments (``conf/force_experiment/*.yaml``): pick and place (tripod, every household prop), pick a
chips can, rotate 90 degrees about the grasp axis and place it on a box, the same then hand it to
a simulated person (:class:`tasks.force.person.Person`: an external wrench from below, pushing up),
pinch a foam brick, turn it 180 degrees about the vertical and hand it over, and a cup held in the
air whose mass grows addition by addition (``coin_mass`` each, poured in smoothly over ``pour``
seconds) before it is handed back: three handfuls of coins (``coins``, the thesis' Figure 4.9) or
25 coins to over half a kilogram (``mass_growth``).

Props start where the hand can close on them: on a support (a box wider than the prop, at
``pick_height``) or in the person's hand; the place support is as wide. Each episode perturbs the
prop's sliding friction by a factor in [1 - ``friction_jitter``, 1 + ``friction_jitter``] (the
environment's random state, i.e. the seed), and the sensors add their noise.

The task knows nothing about the controller: the action is the hand's actuator targets, and the
driver (:mod:`tensorsyn.control.experiment`) calls :meth:`ForceTask.pause` while releasing (the arm stops,
thesis 4.2.3) and :meth:`ForceTask.retreat` once the object is free.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import mujoco
import numpy as np
import torch
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_env import specs
from scipy.optimize import least_squares

from tasks.force.person import Person
from tasks.force.sensors import FingertipForceSensors
from tasks.force.waypoints import WristTrajectory
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import axis_angle_quat, matrix_to_quat, quat_conj, quat_mul, quat_rotate, quat_to_matrix
from tensorsyn.sim.arena import GraspArena
from tensorsyn.sim.osc import UnreachablePose, orientation_error
from tensorsyn.sim.scene import build_grasp_scene

ENDINGS = ("place", "handover")
STARTS = ("table", "person")
ROTATIONS = ("none", "grasp_axis", "vertical")
CURVED = ("cylinder", "sphere")   # props whose surface normal depends on where a finger touches


# s per phase; coin: one addition of coins (poured in over `pour`, then still)
DURATIONS = dict(close=5.0, lift=6.0, transport=1.5, hold=0.5, place=2.0, handover=2.5, open=0.5, retreat=0.8, backoff=0.5,
                 let_go=1.0, coin=0.8, pour=0.5)


@dataclass
class ForceExperiment:
    """One experiment of 4.3.3; durations in seconds, lengths in metres, masses in kg."""

    name: str
    props: Sequence[str]
    grasp_type: str = "tripod"
    prop_grasp_types: dict = field(default_factory=dict)  # prop -> grasp type where it differs from ``grasp_type``
    start: str = "table"                 # table: pick from the table; person: handed over in the air
    ending: str = "place"                # place on the support | hand over to the person
    rotation: str = "none"               # about the grasp (thumb-finger) axis or the vertical
    rotation_deg: float = 0.0
    pick_height: float = 0.08            # the prop starts on a support this tall (the fingers clear the table)
    support_height: float = 0.08         # a support this tall under the place point; 0: the table
    place_offset: Sequence[float] = (0.0, 0.15, 0.0)
    air_height: float = 0.25             # grasp height for start=person
    lift_height: float = 0.08
    press_depth: float = 0.015           # the recorded descent ends this far below first contact
    retreat_height: float = 0.08
    backoff: float = 0.02                # m the hand backs away from fingertips still touching the released prop, before the retreat,
    backoff_force: float = 0.05          # N: ... when they still push with more than this (net); otherwise straight up
    coins: int = 0                       # start=person: additions of coins poured into the object, one per ``coin`` seconds
    coin_mass: float = 0.02              # kg per addition
    squeeze: float | None = None         # m: the latent's pads must close this far below the prop's width (None: runner.squeeze);
                                         # a heavier load needs more (the coins: the grip is ~6 mm of aperture per newton)
    touch_only_grasp_fingers: bool = True  # the prop collides with the grasp fingertips only (see ForceTask)
    # close 5 s: the stable loop gain (conf/controller/grasp_size.yaml K) closes the free hand at ~2 mm/s,
    # and g_max is ~5-10 mm of aperture from contact; lift: 6 s for 8 cm (1.3 cm/s): at 3.2 cm/s the
    # fingertips slid up the props before the 50 Hz loop built grip (docs/simulation.md)
    durations: dict = field(default_factory=dict)  # phase -> s; entries given replace those of DURATIONS

    def __post_init__(self) -> None:
        for value, allowed, key in ((self.start, STARTS, "start"), (self.ending, ENDINGS, "ending"),
                                    (self.rotation, ROTATIONS, "rotation")):
            if value not in allowed:
                raise ValueError(f"experiment {self.name!r}: {key}={value!r}, expected one of {allowed}")
        if self.coins and self.start != "person":
            raise ValueError(f"experiment {self.name!r}: coins need start=person (the cup held in the air)")
        if self.squeeze is not None and self.squeeze < 0:
            raise ValueError(f"experiment {self.name!r}: squeeze={self.squeeze} must be >= 0 (or null)")
        if self.coins < 0 or self.coin_mass <= 0:
            raise ValueError(f"experiment {self.name!r}: coins={self.coins} must be >= 0 and coin_mass={self.coin_mass} positive")
        unknown = sorted(set(self.durations) - set(DURATIONS))
        if unknown:
            raise ValueError(f"experiment {self.name!r}: durations {unknown} are not phases of {sorted(DURATIONS)}")
        unknown = sorted(set(self.prop_grasp_types) - set(self.props))
        if unknown:
            raise ValueError(f"experiment {self.name!r}: prop_grasp_types names {unknown}, which are not among its props {list(self.props)}")
        self.props = list(self.props)
        self.prop_grasp_types = dict(self.prop_grasp_types)
        self.durations = {**DURATIONS, **self.durations}

    def for_prop(self, prop: str) -> "ForceExperiment":
        """This experiment as run on ``prop``: with the prop's own grasp type where it has one."""
        return replace(self, grasp_type=self.prop_grasp_types.get(prop, self.grasp_type))


def _rot(axis: np.ndarray, deg: float) -> np.ndarray:
    return quat_to_matrix(axis_angle_quat(axis, np.deg2rad(deg)))


def grasp_tips(hand: HandSpec, grasp_type: str, tips: Sequence[str]) -> list[int]:
    """Indices into ``tips`` of the fingertips whose segments the grasp type's contact points lie on."""
    bodies = {hand.contact_points[p].body for p in hand.grasp_type_specs[grasp_type].contacts}
    used = [i for i, t in enumerate(tips) if hand.contact_points[hand.pads[t]].body in bodies]
    if not used:
        raise ValueError(f"grasp type {grasp_type!r}: none of the sensed fingertips {list(tips)} touches the object")
    return used


def grasp_frame(hand: HandSpec, posture: torch.Tensor, grasp_type: str) -> tuple[np.ndarray, np.ndarray]:
    """(grasp centre, unit opposition axis thumb -> fingers), hand frame, from the type's contact points."""
    contacts = hand.grasp_type_specs[grasp_type].contacts
    pts, _ = HandKinematics(hand).points(posture.to(torch.float64), list(contacts))
    sides = torch.tensor(list(contacts.values()), dtype=torch.float64)
    neg, pos = pts[sides < 0].mean(0), pts[sides > 0].mean(0)
    axis = (pos - neg) / (pos - neg).norm()
    return ((neg + pos) / 2).numpy(), axis.numpy()


def lowest_point(obj: ObjectSpec, rot: np.ndarray) -> float:
    """How far the object reaches below its centre (m) when its frame has world rotation ``rot``."""
    up = rot[2]  # world z in the object frame
    if obj.shape == "sphere":
        return obj.size[0]
    if obj.shape == "box":
        return float(np.abs(up) @ np.asarray(obj.size))
    r, h = obj.size
    return float(abs(up[2]) * h + r * np.sqrt(max(0.0, 1 - up[2] ** 2)))


class ForceTask(composer.Task):
    """Hand on a mocap wrist, one prop, a table (floor at z = 0), optionally a box, a simulated person.

    Call :meth:`set_grasp` with a recorded grasp before each reset: the prop rests on its support in
    the pose that puts the wrist highest above it, and the wrist holds it at the recorded pose.
    Observables: ``fingertip_force`` [n_tips, 3] (sensor frames, noisy), ``fingertip_rotation``.

    With ``touch_only_grasp_fingers`` the prop collides with the world and with the distal segments
    (the sensed fingertips) of the fingers the grasp type uses, nothing else of the hand: a
    precision grasp held only at the sensors. Otherwise the decoded postures (learnt on the
    dataset's objects) press the props with middle segments, palm or resting fingers, forces the
    fingertip sensors cannot see, and the resting fingers jam against the props.

    Parts, each built by Hydra (``conf/force_task/``): ``sensor`` a partial
    :class:`~tasks.force.sensors.FingertipForceSensors` (completed with the compiled model),
    ``person`` a partial :class:`~tasks.force.person.Person`; ``robot``: None welds the free wrist
    to a mocap target on the waypoints; a robot factory (``conf/robot/jaco.yaml``, called with the
    arena and the hand) attaches the hand at the wrist of the Jaco (:class:`tasks.arm.JacoRobot`)
    whose operational space controller makes the wrist follow them; ``base_offsets`` then places
    its base per episode (None: the robot's base_pos).
    """

    def __init__(self, hand: HandSpec, obj: ObjectSpec, experiment: ForceExperiment, physics: PhysicsOptions, *,
                 sensor: Callable[..., FingertipForceSensors], person: Callable[[], Person], robot: Callable | None,
                 base_offsets: Sequence[Sequence[float]] | None, control_timestep: float, condim: int, support_margin: float,
                 friction_jitter: float):
        if support_margin < 0 or not 0 <= friction_jitter < 1:
            raise ValueError(f"support_margin={support_margin} must be >= 0 and friction_jitter={friction_jitter} in [0, 1)")
        self.friction_jitter = float(friction_jitter)
        self.experiment, self.obj = experiment, obj
        arena = GraspArena(floor_z=0.0)
        place = np.asarray(experiment.place_offset, dtype=float)
        # wider than the prop in every resting pose; a shelf only the prop touches (collision bit 4): the
        # recorded grasps come from free dataset objects and some put the thumb below the prop's base
        half = max(obj.size) + support_margin
        for name, xy, height in (("pick_support", (0.0, 0.0), experiment.pick_height if experiment.start == "table" else 0.0),
                                 ("place_support", place[:2], experiment.support_height if experiment.ending == "place" else 0.0)):
            if height > 0:
                arena.mjcf_model.worldbody.add("geom", name=name, type="box", size=[half, half, height / 2],
                                               pos=[xy[0], xy[1], height / 2], rgba=[0.55, 0.45, 0.35, 1],
                                               contype=4, conaffinity=4)
        arena.add_camera("side", (0.45, 0.08, 0.3), (0.0, 0.08, 0.1))
        if robot is not None:
            if base_offsets is not None and (not len(base_offsets) or any(len(o) != 3 for o in base_offsets)):
                raise ValueError(f"robot_base_offsets={base_offsets}: expected a list of [along, lateral, height] offsets (m)")
            self._base_offsets = base_offsets
            self.robot = robot(arena, hand)
            self._robot_frame = mjcf.get_attachment_frame(self.robot.entity.mjcf_model)
            self.scene = build_grasp_scene(hand, obj, physics, "fixed", ((0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0)),
                                           condim=condim, arena=arena, hand_entity=self.robot.hand)
        else:
            # weld mount: the wrist is a free body welded to the mocap target, so it has real velocities
            # and friction at the fingertips can carry the prop (a mocap-rooted hand has zero velocity)
            self.robot = None
            self.scene = build_grasp_scene(hand, obj, physics, "weld", ((0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0)),
                                           condim=condim, arena=arena)
        self.scene.prop.geom.priority = 1  # contacts use the prop's friction, not max(hand, prop)
        self._hand = self.scene.hand_entity
        self.sensors = sensor(self.scene.model, hand, body_prefix=self._hand.mount_body.full_identifier[:-len(hand.root_body)])
        self.grasp_tips = grasp_tips(hand, experiment.grasp_type, self.sensors.tips)
        self._kinematics = HandKinematics(hand)
        self._capsules = self._grasp_capsules(hand, experiment.grasp_type)
        self.person = person()
        n_sub = int(round(control_timestep / physics.timestep))
        if n_sub < 1 or abs(n_sub * physics.timestep - control_timestep) > 1e-9:
            raise ValueError(f"control_timestep={control_timestep} must be a multiple of physics.timestep={physics.timestep}")
        self.set_timesteps(control_timestep=control_timestep, physics_timestep=physics.timestep)
        self._n_sub = n_sub
        b = self.scene.object_body_id
        self.obj_mass0, self._inertia0 = float(self.scene.model.body_mass[b]), self.scene.model.body_inertia[b].copy()
        model, dofs = self.scene.model, self.scene.object_dof_adr
        self._derived0 = dict(body_invweight0=model.body_invweight0[b].copy(), dof_invweight0=model.dof_invweight0[dofs].copy(),
                              dof_M0=model.dof_M0[dofs].copy(), world_mass=float(model.body_subtreemass[0]))
        self._random = np.random.RandomState(0)
        self._reading = None
        self._grasp = None
        self.trajectory: WristTrajectory | None = None
        self._tau, self._paused, self._time = 0.0, False, 0.0
        self._wrist = None                 # commanded wrist (mount) pose
        self._err_sum, self._err_max, self._err_n = 0.0, 0.0, 0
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
        object's recorded orientation in the hand frame (dataset); the object is placed by
        :meth:`_placement` (its graspable side turned minimally onto the contact points' axis). The
        joints start at ``start_posture`` (the open pre-grasp), at rest: starting from the flat hand,
        the fingers swept through the prop on their way there and knocked light props away."""
        self._start_posture = start_posture.double().numpy()
        self._grasp = self._placement(posture, grasp_type, obj_quat)
        self._tip_segments = self._capsule_segments(posture)

    def _placement(self, posture: torch.Tensor, grasp_type: str, obj_quat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(object centre, object rotation, opposition axis) in the hand frame for the grasp at ``posture``.

        The graspable side is turned onto the opposition axis of the grasp type's contact points. A
        box is centred between them: its flat faces oppose whichever part of the pads touches. A
        curved prop (cylinder, sphere) is seated where the grasp fingertips' distal capsules, the
        geoms that touch it, are equally far from its surface, so the fingers reach it together: centred
        between the pad points, the middle finger's tip met the chips can first (at the open
        posture), pushed it across its support until the others touched, and the three settled where
        their normals did not balance (docs/simulation.md)."""
        centre, axis = grasp_frame(self.scene.hand, posture, grasp_type)
        rot = quat_to_matrix(obj_quat)
        side = rot @ self.obj.side_axis(self.obj.sides[0]).numpy()
        side = side if side @ axis >= 0 else -side
        cross, dot = np.cross(side, axis), float(np.clip(side @ axis, -1.0, 1.0))
        if np.linalg.norm(cross) > 1e-9:
            rot = _rot(cross / np.linalg.norm(cross), np.rad2deg(np.arccos(dot))) @ rot
        if self.obj.shape in CURVED:
            segments = self._capsule_segments(posture)

            def unequal(shift):
                clearance = self._surface(segments, centre + shift, rot)[0]
                return np.concatenate([clearance - clearance.mean(), 0.01 * shift])  # no drift along a cylinder's axis
            centre = centre + least_squares(unequal, np.zeros(3), xtol=1e-10).x
        return centre, rot, axis

    def _grasp_capsules(self, hand: HandSpec, grasp_type: str) -> list[tuple[int, int, np.ndarray, np.ndarray, float, float]]:
        """Per grasp fingertip: (kinematics body, side of the grasp (-1 thumb, +1 fingers), capsule
        centre and axis in the body frame, half-length, radius) of the distal capsule its pad lies on."""
        sides = {hand.contact_points[p].body: s for p, s in hand.grasp_type_specs[grasp_type].contacts.items()}
        prefix = self._hand.mount_body.full_identifier[:-len(hand.root_body)]
        model, out = self.scene.model, []
        for i in self.grasp_tips:
            pad = hand.contact_points[hand.pads[self.sensors.tips[i]]]
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, prefix + pad.geom)
            if g < 0 or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
                raise ValueError(f"fingertip {self.sensors.tips[i]!r}: pad geom {pad.geom!r} is not a capsule of the compiled model")
            axis = quat_to_matrix(model.geom_quat[g].copy())[:, 2]
            out.append((self._kinematics.body_id(pad.body), sides[pad.body], model.geom_pos[g].copy(), axis,
                        float(model.geom_size[g][1]), float(model.geom_size[g][0])))
        return out

    def _capsule_segments(self, posture: torch.Tensor) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(end, other end, radius) of each grasp fingertip's distal capsule, hand frame, at ``posture``."""
        rot, pos = (v.numpy() for v in self._kinematics.body_frames(posture.to(torch.float64)))
        return [(pos[b] + rot[b] @ (c - half * a), pos[b] + rot[b] @ (c + half * a), radius)
                for b, _, c, a, half, radius in self._capsules]

    def _surface(self, segments, centre: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(clearance (m), unit outward surface normal [n, 3]) of each capsule from a curved prop with its
        centre and rotation: the normal at the capsule's closest point, along which it presses."""
        s = np.linspace(0.0, 1.0, 41)[:, None]
        clearance, normal = [], []
        for a, b, radius in segments:
            rel = a + s * (b - a) - centre
            if self.obj.shape == "cylinder":  # distance from the axis
                rel = rel - np.outer(rel @ rot[:, 2], rot[:, 2])
            dist = np.linalg.norm(rel, axis=-1)
            k = int(dist.argmin())
            clearance.append(dist[k] - radius - self.obj.size[0])
            normal.append(rel[k] / max(dist[k], 1e-12))
        return np.asarray(clearance), np.asarray(normal)

    def squeeze_misalignment(self, posture: torch.Tensor, grasp_type: str, obj_quat) -> float:
        """Angle (degrees) by which the thumb's side fails to oppose the fingers' side when the grasp at
        ``posture`` squeezes the prop seated for it: between the mean outward surface normal under the
        thumb-side capsules and the opposite of the mean under the finger-side ones. Zero: a squeeze
        with equal finger forces balances on its normal forces alone. More: the normals' sum points
        sideways and the fingertips' friction carries it, an internal tangential force the
        controller's f_t reads as load (the chips can's seed-0 and seed-1 tripods, 24 degrees: 2.1-3.8 N
        sideways at 4.4-6.2 N mean normal force, on its support). A box's opposed flat faces: zero."""
        if self.obj.shape not in CURVED:
            return 0.0
        centre, rot, _ = self._placement(posture, grasp_type, obj_quat)
        normal = self._surface(self._capsule_segments(posture), centre, rot)[1]
        side = np.array([c[1] for c in self._capsules])
        thumb, fingers = normal[side < 0].mean(0), normal[side > 0].mean(0)
        cos = -(thumb @ fingers) / max(np.linalg.norm(thumb) * np.linalg.norm(fingers), 1e-12)
        return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))

    def _wrist_for(self, centre_world: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrist (mount) position and quaternion putting the object centre at ``centre_world`` with hand rotation ``rot``."""
        return centre_world - rot @ self._grasp[0], matrix_to_quat(rot)

    def _resting_rotation(self) -> tuple[np.ndarray, np.ndarray]:
        """(object world rotation, hand world rotation): the prop rests on a face (a cylinder on an end)
        and, among those poses and 30-degree turns about the vertical whose grasp fingertips stay above
        the prop's base, the wrist is highest above it. The supports collide with the prop only, so a
        pose with a fingertip below the base puts it inside the support, under the prop: the boxes'
        wrist-highest pose held them between the thumb on top and the index and middle 1.3-2.4 cm
        inside the support, and the retreat after the release lifted them off again."""
        c, rot_ho, _ = self._grasp
        faces = [np.eye(3), _rot([1, 0, 0], 180)]
        if self.obj.shape != "cylinder":
            faces += [_rot([1, 0, 0], 90), _rot([1, 0, 0], -90), _rot([0, 1, 0], 90), _rot([0, 1, 0], -90)]
        best = None
        for face in faces:
            for yaw in range(0, 360, 30):
                rot_wo = _rot([0, 0, 1], yaw) @ face
                rot_wh = rot_wo @ rot_ho.T
                tips = min(min((rot_wh @ (a - c))[2], (rot_wh @ (b - c))[2]) - r for a, b, r in self._tip_segments)
                if tips < -lowest_point(self.obj, rot_wo):
                    continue
                height = float((rot_wh @ -c)[2]) / np.linalg.norm(c)
                if best is None or height > best[0] + 1e-9:
                    best = (height, rot_wo, rot_wh)
        if best is None:
            raise ValueError(f"prop {self.obj.name!r}, grasp type {self.experiment.grasp_type!r}: in no resting pose do the "
                             "grasp fingertips stay above the prop's base; the hand cannot close on it from its support")
        return best[1], best[2]

    def _upward_turn(self, axis_world: np.ndarray, centre: np.ndarray, rot0: np.ndarray) -> np.ndarray:
        """The turn by ``rotation_deg`` about the grasp axis, in the sense that leaves the wrist highest:
        the Shadow mount sits 30-40 cm behind the grasp centre, and the other sense swung it down to
        the table (3.5 cm above it for the chips can's 90-degree turn), where the place descent drove
        the forearm into the floor and the tilted hand lifted the can 5 cm instead of setting it down."""
        turns = [_rot(axis_world, sign * self.experiment.rotation_deg) for sign in (1.0, -1.0)]
        return max(turns, key=lambda turn: self._wrist_for(centre, turn @ rot0)[0][2])

    def _build_trajectory(self) -> tuple[np.ndarray, np.ndarray]:
        """Pre-record the wrist waypoints; returns the object's start position and rotation (world)."""
        exp, d, obj = self.experiment, self.experiment.durations, self.obj
        obj_rot, rot0 = self._resting_rotation()
        axis_world = rot0 @ self._grasp[2]
        bottom = lowest_point(obj, obj_rot)
        if exp.start == "table":
            centre = np.array([0.0, 0.0, exp.pick_height + bottom])
        else:
            centre = np.array([0.0, 0.0, exp.air_height])
        grasp = centre  # the wrist waypoints place the object centre
        turn = {"none": np.eye(3), "grasp_axis": self._upward_turn(axis_world, grasp, rot0),
                "vertical": _rot([0.0, 0.0, 1.0], exp.rotation_deg)}[exp.rotation]
        traj = WristTrajectory(tool=np.asarray(self._grasp[0], dtype=float))  # the grasp centre moves on straight lines
        traj.add(0.0, *self._wrist_for(grasp, rot0), "close").add(d["close"], *self._wrist_for(grasp, rot0), "close")
        if exp.start == "person":
            traj.add(d["let_go"], *self._wrist_for(grasp, rot0), "let_go")
            for i in range(exp.coins):
                traj.add(d["coin"], *self._wrist_for(grasp, rot0), f"coin_{i + 1}")
            carried = grasp
        else:
            lifted = grasp + [0.0, 0.0, exp.lift_height]
            carried = lifted + np.asarray(exp.place_offset, dtype=float)
            traj.add(d["lift"], *self._wrist_for(lifted, rot0), "lift")
            traj.add(d["transport"], *self._wrist_for(carried, turn @ rot0), "transport")
        traj.add(d["hold"], *self._wrist_for(carried, turn @ rot0), "hold")
        if exp.ending == "place":
            carried_obj_rot = turn @ obj_rot
            obj_centre = carried
            drop = obj_centre[2] - lowest_point(obj, carried_obj_rot) - exp.support_height + exp.press_depth
            end = carried - [0.0, 0.0, drop]
            self.place_target = obj_centre - [0.0, 0.0, drop - exp.press_depth]
            traj.add(d["place"], *self._wrist_for(end, turn @ rot0), "place")
        else:
            end = carried
            traj.add(d["handover"], *self._wrist_for(end, turn @ rot0), "handover")
        traj.add(d["open"], *self._wrist_for(end, turn @ rot0), "open")
        traj.add(d["retreat"], *self._wrist_for(end + [0.0, 0.0, exp.retreat_height], turn @ rot0), "retreat")
        self.trajectory = traj
        return centre, obj_rot

    def initialize_episode_mjcf(self, random_state):
        """Jaco: the base stands at the first of ``base_offsets`` (along, lateral, height) from which the
        arm reaches the start pose and follows the waypoints (:meth:`_arm_follows`), in the horizontal
        frame of the fingers' direction at the first waypoint, so that every prop's grasp pose (the
        wrist's yaw follows the prop's resting pose) starts within the arm's reach. From a single base
        the 6-DoF arm met its wrist singularity in the turns of some episodes and not of others."""
        if self.robot is None or self._base_offsets is None or self._grasp is None:
            return
        self._build_trajectory()
        pos, quat, _ = self.trajectory.pose(0.0)
        fingers = quat_rotate(quat, [0.0, 0.0, 1.0])[:2]
        if np.linalg.norm(fingers) < 1e-6:
            raise ValueError("robot_base_offsets: the hand points straight down at the first waypoint; give base_pos instead")
        along = fingers / np.linalg.norm(fingers)
        lateral = np.array([-along[1], along[0]])
        for a, b, height in self._base_offsets:
            self._robot_frame.pos = [*(pos[:2] + a * along + b * lateral), height]
            if self._arm_follows(mjcf.Physics.from_mjcf_model(self.root_entity.mjcf_model)):
                return
        raise UnreachablePose(f"jaco: from none of robot_base_offsets={[list(o) for o in self._base_offsets]} does the arm "
                              "reach the start pose and follow the waypoints within its joint speed limits")

    def _arm_follows(self, physics, dt: float = 0.05) -> bool:
        """Whether, with the base where the MJCF has it now (``physics`` compiled from it), the arm
        reaches the start pose clear of the table and follows the waypoints up to the release."""
        data, model = physics.data.ptr, physics.model.ptr
        data.qpos[self.scene.hand_qpos_adr] = self._start_posture  # the hand's wrist joints set the palm's place on the mount
        self.robot.bind(physics)
        mujoco.mj_kinematics(model, data)
        try:
            self.robot.reset(physics, *self._palm_target(data, *self.trajectory.pose(0.0)[:2]))
        except UnreachablePose:
            return False
        poses = (self._palm_target(data, *self.trajectory.pose(t)[:2]) for t in np.arange(dt, self.open_time(), dt))
        return self.robot.follows(physics, poses, dt)

    def initialize_episode(self, physics, random_state):
        if self._grasp is None:
            raise RuntimeError("ForceTask.set_grasp(...) must be called before reset")
        self._random = random_state
        self._reading = None
        data, model = physics.data.ptr, physics.model.ptr
        b = self.scene.object_body_id
        self._set_mass(model, self.obj_mass0)  # undo the coins
        g = self.scene.object_geom_id
        model.geom_friction[g, 0] = self.obj.friction[0] * random_state.uniform(1 - self.friction_jitter, 1 + self.friction_jitter)
        centre, obj_rot = self._build_trajectory()
        pos, quat, _ = self.trajectory.pose(0.0)
        data.qpos[self.scene.hand_qpos_adr] = self._start_posture  # pre-shaped: no finger sweeps through the prop
        data.qvel[self.scene.hand_dof_adr] = 0.0
        if self.robot is None:
            data.mocap_pos[self.scene.mocap_id], data.mocap_quat[self.scene.mocap_id] = pos, quat
            free = self.scene.mount_qpos_adr[0]
            data.qpos[free:free + 7] = np.concatenate([pos, quat])
            data.qvel[self.scene.model.jnt_dofadr[self.scene.model.body_jntadr[self.scene.mount_body_id]] + np.arange(6)] = 0.0
        else:  # arm joints by IK for the first waypoint (the hand joints at the start posture)
            self.robot.bind(physics)
            mujoco.mj_kinematics(model, data)
            self.robot.reset(physics, *self._palm_target(data, pos, quat))
        self._wrist = (pos, quat)
        self._err_sum, self._err_max, self._err_n = 0.0, 0.0, 0
        data.qpos[self.scene.object_qpos_adr] = np.concatenate([centre, matrix_to_quat(obj_rot)])
        data.qvel[self.scene.object_dof_adr] = 0.0
        data.ctrl[self.scene.actuator_ids] = self.scene.posture_to_ctrl(self._start_posture)[self.scene.actuator_ids]
        self._tau, self._paused, self._time = 0.0, False, 0.0
        self.person.reset()
        if self.experiment.start == "person":
            self.person.hold(centre)
        if self.experiment.touch_only_grasp_fingers:
            self._restrict_contacts(model)
        g = self.scene.object_geom_id
        model.geom_contype[g] |= 4  # the supports' collision bit: only the prop has it
        model.geom_conaffinity[g] |= 4
        mujoco.mj_forward(model, data)

    def _restrict_contacts(self, model) -> None:
        """Collision bit 2 on the prop, the world's geoms and the grasp fingers' distal segments only."""
        g = self.scene.object_geom_id
        hand_root = model.body_rootid[self.sensors.body_ids[0]]
        fingers = {int(self.sensors.body_ids[i]) for i in self.grasp_tips}
        for geom in range(model.ngeom):
            body = model.geom_bodyid[geom]
            if geom == g:
                model.geom_contype[geom], model.geom_conaffinity[geom] = 2, 2
            elif model.body_rootid[body] != hand_root or body in fingers:
                model.geom_conaffinity[geom] |= 2

    def _palm_target(self, data, pos, quat) -> tuple[np.ndarray, np.ndarray]:
        """The palm pose (the arm's end effector) that puts the wrist (mount) at (``pos``, ``quat``)
        with the hand's wrist joints as they are now: the palm moves relative to the mount."""
        m, p = self.scene.mount_body_id, self.robot.palm_id
        inv = quat_conj(data.xquat[m])
        rel_pos, rel_quat = quat_rotate(inv, data.xpos[p] - data.xpos[m]), quat_mul(inv, data.xquat[p])
        return np.asarray(pos, float) + quat_rotate(quat, rel_pos), quat_mul(quat, rel_quat)

    def _drive_wrist(self, physics, pos, quat) -> None:
        """Command the wrist pose: the mocap target, or the Jaco's OSC target and joint velocities."""
        data = physics.data.ptr
        self._wrist = (pos, quat)
        if self.robot is None:
            data.mocap_pos[self.scene.mocap_id], data.mocap_quat[self.scene.mocap_id] = pos, quat
            return
        err = float(np.linalg.norm(data.xpos[self.scene.mount_body_id] - pos))
        self._err_sum, self._err_max, self._err_n = self._err_sum + err, max(self._err_max, err), self._err_n + 1
        palm_pos, palm_quat = self._palm_target(data, pos, quat)
        osc = self.robot.osc
        self.robot.displace(physics, palm_pos - osc.target_pos, orientation_error(palm_quat, osc.target_quat))

    def tracking_error(self) -> dict[str, float]:
        """Jaco only: mean and largest distance (mm) of the wrist from its commanded waypoint pose."""
        return {"wrist_error_mm": 1000 * self._err_sum / max(1, self._err_n), "wrist_error_max_mm": 1000 * self._err_max}

    # ---- driver hooks ---------------------------------------------------------------------------
    def pause(self, paused: bool) -> None:
        """Stop (or resume) the wrist on its trajectory: the arm halts while the hand releases."""
        self._paused = bool(paused)

    def retreat(self, physics) -> None:
        """The object is released: replace the rest of the trajectory by a move straight up from here,
        after backing off by ``backoff`` along the force with which the prop still pushes the fingertips
        (where it exceeds ``backoff_force``)."""
        d = self.experiment.durations
        if self.robot is None:
            pos, quat = physics.data.mocap_pos[self.scene.mocap_id].copy(), physics.data.mocap_quat[self.scene.mocap_id].copy()
        else:
            pos, quat = (np.array(v, dtype=float) for v in self._wrist)
        traj = WristTrajectory().add(0.0, pos, quat, "retreat")
        push = self.sensors.world_forces(physics.data.ptr).sum(0)  # the prop pushes the fingertips still touching it this way
        if np.linalg.norm(push) > self.experiment.backoff_force:  # back off along it first: lifting straight up dragged
            # the prop along (thrown); a weaker push has no reliable direction (backing off swept the fingers into the can)
            pos = pos + self.experiment.backoff * push / np.linalg.norm(push)
            traj.add(d["backoff"], pos, quat, "retreat")
        traj.add(d["retreat"], pos + [0.0, 0.0, self.experiment.retreat_height], quat, "retreat")
        self.trajectory, self._tau, self._paused = traj, 0.0, False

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

    # ---- what the driver reads ------------------------------------------------------------------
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
        """Trajectory phases in which the hand carries the object (slip counts, no release is right)."""
        return {"lift", "transport", "hold", "let_go"} | {p for p in self.trajectory.phases if p.startswith("coin_")}

    def posture_to_ctrl(self, posture: np.ndarray) -> np.ndarray:
        """The hand action (actuator targets) holding ``posture`` [n_joints]."""
        return self.scene.posture_to_ctrl(posture)[self.scene.actuator_ids]

    def _hand_prop_contacts(self, data):
        g, hand = self.scene.object_geom_id, self.scene.hand_geom_ids
        for i in range(data.ncon):
            c = data.contact[i]
            if (c.geom1 == g and c.geom2 in hand) or (c.geom2 == g and c.geom1 in hand):
                yield c

    def penetration(self, physics) -> float:
        """Deepest hand-prop penetration (m) in the current state."""
        return max([-float(c.dist) for c in self._hand_prop_contacts(physics.data.ptr)], default=0.0)

    def measure(self, physics) -> dict[str, float | np.ndarray]:
        """This step's noise-free measurements: mean normal force, each grasp fingertip's normal force and summed tangential force
        (norm of the world vector sum) on the grasp's fingertips (N), object position in the hand frame and the world (m), object speed (m/s),
        any hand-prop contact, and the object mass (kg)."""
        data = physics.data.ptr
        b = self.scene.object_body_id
        force, rot = (v[self.grasp_tips] for v in self.sensors.exact(data))
        tangential = np.einsum("tij,tj->i", rot[:, :, :2], force[:, :2])  # world vector sum, as the controller's f_t
        return {"f_n": float(force[:, 2].mean()), "f_t": float(np.linalg.norm(tangential)), "tip_normals": force[:, 2].copy(),
                "pos_in_hand": self.scene.object_pose_in_hand(data)[0].copy(), "object_pos": data.xpos[b].copy(),
                "speed": float(np.linalg.norm(data.qvel[self.scene.object_dof_adr[:3]])),
                "contact": any(True for _ in self._hand_prop_contacts(data)), "mass": float(physics.model.body_mass[b])}

    def diverged(self, physics) -> bool:
        """The state is not finite or moves absurdly fast: the solver lost the contacts."""
        d = physics.data.ptr
        return not (np.isfinite(d.qvel).all() and np.isfinite(d.efc_force[:d.nefc]).all() and np.abs(d.qvel).max() < 1e4)

    def on_target(self, let_go: np.ndarray, final: np.ndarray, place_tolerance: float, handover_tolerance: float) -> bool:
        """Placing: the hand let go of the object (its position ``let_go`` at the last hand contact)
        within ``place_tolerance`` of the placing target, and at the end (``final``) it still rests at
        the support's height: the chips can, placed lying on its side, rolls on at 2 cm/s after the
        fingers brush it on their way up (no rolling resistance in the contact), which is not a
        misplacement. Handover: at the end the object is where the person took it."""
        if self.experiment.ending == "place":
            return (float(np.linalg.norm(let_go - self.place_target)) < place_tolerance
                    and abs(float(final[2] - self.place_target[2])) < place_tolerance)
        return self.person.target is not None and float(np.linalg.norm(final - self.person.target)) < handover_tolerance

    # ---- physics hooks --------------------------------------------------------------------------
    def action_spec(self, physics):
        lo, hi = self.scene.ctrl_range.T
        return specs.BoundedArray(shape=lo.shape, dtype=np.float64, minimum=lo, maximum=hi, name="hand_ctrl")

    def before_step(self, physics, action, random_state):
        action = np.asarray(action, dtype=float)
        if not np.all(np.isfinite(action)):
            raise ValueError("ForceTask: the hand action has non-finite entries")
        physics.data.ctrl[self.scene.actuator_ids] = action

    def _set_mass(self, model, mass: float) -> None:
        """The prop's mass, its inertia scaled alike, and the constants MuJoCo derives from them once, at
        compile time, scaled alike (what ``mj_setConst`` would give; it cannot run here, the episode's
        collision bits differ from the compiled ones): the inverse weights that scale each contact's
        softness, the mass matrix diagonal at qpos0, the subtree masses. Left at the empty cup's 8 g,
        they made the contacts of the 233 g cup 29 times too soft: it crept out of a grip with 1.5 times
        the friction it needed."""
        b, dofs, scale, c = self.scene.object_body_id, self.scene.object_dof_adr, mass / self.obj_mass0, self._derived0
        model.body_mass[b], model.body_inertia[b] = mass, self._inertia0 * scale
        model.body_invweight0[b], model.dof_invweight0[dofs] = c["body_invweight0"] / scale, c["dof_invweight0"] / scale
        model.dof_M0[dofs] = c["dof_M0"] * scale
        model.body_subtreemass[b], model.body_subtreemass[0] = mass, c["world_mass"] + mass - self.obj_mass0

    def before_substep(self, physics, action, random_state):
        data, model, exp = physics.data.ptr, physics.model.ptr, self.experiment
        dt = model.opt.timestep
        self._time += dt
        if not self._paused:
            self._tau += dt
        pos, quat, phase = self.trajectory.pose(self._tau)
        self._drive_wrist(physics, pos, quat)
        b = self.scene.object_body_id
        if phase == "let_go":
            self.person.let_go(self._time)
        if phase.startswith("coin_"):  # coin k poured in over `pour` seconds: the mass grows smoothly
            k = int(phase.split("_")[1])
            share = min(1.0, (self._tau - self.trajectory.phase_start(phase)) / exp.durations["pour"])
            self._set_mass(model, self.obj_mass0 + (k - 1 + share) * exp.coin_mass)
        if phase == "handover" and not self.person.engaged and any(True for _ in self._hand_prop_contacts(data)):
            self.person.engage(self._time, data.xpos[b].copy())  # takes it from the hand, not from the floor
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        data.xfrc_applied[b] = self.person.wrench(self._time, float(model.body_mass[b]), float(model.body_inertia[b].mean()),
                                                  model.opt.gravity, data.xpos[b], vel[3:], vel[:3])

    def get_reward(self, physics):
        return 0.0

    def should_terminate_episode(self, physics):
        return self.done()
