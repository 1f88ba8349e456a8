"""A pre-recorded wrist trajectory: timed waypoints (position + unit quaternion), played on a mocap body.

Orientations interpolate by slerp between consecutive waypoints and the ``tool`` point (a point
fixed in the wrist frame, e.g. the grasp centre) moves on the straight line between the waypoints'
tool positions; the wrist pose follows from both. Interpolating the wrist position itself would
swing the grasp centre, 30-40 cm ahead of the Shadow mount, off its path by up to
|tool| (1 - cos(angle / 2)) during a turn: 4.8 cm down into the place support for a 90 degree turn.
Before the first and after the last waypoint the pose is held.

:func:`plan` pre-records an experiment's waypoints for a seated grasp (:mod:`tasks.force.seating`),
:func:`retreat` the move away from a released prop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tasks.force.seating import rot
from tensorsyn.objects import ObjectSpec
from tensorsyn.rotations import matrix_to_quat, quat_rotate


def slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions (w, x, y, z), shortest arc."""
    dot = float(np.dot(q0, q1))
    if dot < 0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(dot)
    return (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)


@dataclass
class WristTrajectory:
    """Waypoints at strictly increasing ``times`` (s); each segment has the name of the phase it ends."""

    times: list[float] = field(default_factory=list)
    pos: list[np.ndarray] = field(default_factory=list)
    quat: list[np.ndarray] = field(default_factory=list)
    phases: list[str] = field(default_factory=list)
    tool: np.ndarray = field(default_factory=lambda: np.zeros(3))   # wrist frame

    def add(self, duration: float, pos, quat, phase: str) -> "WristTrajectory":
        """Append a waypoint ``duration`` seconds after the last (the first waypoint: duration 0)."""
        if self.times and duration <= 0:
            raise ValueError(f"waypoint {phase!r}: duration {duration} must be positive")
        t = (self.times[-1] if self.times else 0.0) + float(duration)
        q = np.asarray(quat, dtype=float)
        self.times.append(t)
        q = q / np.linalg.norm(q)
        self.pos.append(np.asarray(pos, dtype=float) + quat_rotate(q, np.asarray(self.tool, dtype=float)))  # tool point
        self.quat.append(q)
        self.phases.append(phase)
        return self

    @property
    def duration(self) -> float:
        return self.times[-1]

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray, str]:
        """(wrist position, quaternion, phase name) at time ``t``."""
        if t <= self.times[0]:
            tool, quat, phase = self.pos[0], self.quat[0], self.phases[min(1, len(self.phases) - 1)]
        elif t >= self.times[-1]:
            tool, quat, phase = self.pos[-1], self.quat[-1], self.phases[-1]
        else:
            i = int(np.searchsorted(self.times, t, side="right"))
            s = (t - self.times[i - 1]) / (self.times[i] - self.times[i - 1])
            tool, quat, phase = (1 - s) * self.pos[i - 1] + s * self.pos[i], slerp(self.quat[i - 1], self.quat[i], s), self.phases[i]
        return tool - quat_rotate(quat, np.asarray(self.tool, dtype=float)), quat, phase

    def phase_start(self, phase: str) -> float:
        """Start time of the first segment named ``phase``."""
        for i, name in enumerate(self.phases[1:], start=1):
            if name == phase:
                return self.times[i - 1]
        raise KeyError(f"no phase {phase!r} in {self.phases[1:]}")


def wrist_for(grasp_centre: np.ndarray, centre_world: np.ndarray, rot_wh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Wrist (mount) position and quaternion putting the object centre (``grasp_centre`` in the hand
    frame) at ``centre_world`` with hand rotation ``rot_wh``."""
    return centre_world - rot_wh @ grasp_centre, matrix_to_quat(rot_wh)


def upward_turn(axis_world: np.ndarray, deg: float, grasp_centre: np.ndarray, centre: np.ndarray, rot0: np.ndarray) -> np.ndarray:
    """The turn by ``deg`` about the grasp axis, in the sense that leaves the wrist highest:
    the Shadow mount sits 30-40 cm behind the grasp centre, and the other sense swung it down to
    the table (3.5 cm above it for the chips can's 90-degree turn), where the place descent drove
    the forearm into the floor and the tilted hand lifted the can 5 cm instead of setting it down."""
    turns = [rot(axis_world, sign * deg) for sign in (1.0, -1.0)]
    return max(turns, key=lambda turn: wrist_for(grasp_centre, centre, turn @ rot0)[0][2])


def plan(exp, obj: ObjectSpec, grasp: tuple[np.ndarray, np.ndarray, np.ndarray], obj_rot: np.ndarray,
         rot0: np.ndarray) -> tuple[WristTrajectory, np.ndarray, np.ndarray | None]:
    """The wrist waypoints of experiment ``exp`` (a :class:`~tasks.force.experiment.ForceExperiment`)
    for the seated ``grasp`` (hand-frame centre, rotation, opposition axis), the prop resting at
    world rotation ``obj_rot`` under the hand at ``rot0``: (trajectory, the object's start centre
    (world), the place target (None for a handover))."""
    d, c = exp.durations, np.asarray(grasp[0], dtype=float)
    axis_world = rot0 @ grasp[2]
    centre = exp.start.centre(obj, obj_rot)
    grasp_at = centre  # the wrist waypoints place the object centre
    turn = {"none": np.eye(3), "grasp_axis": upward_turn(axis_world, exp.rotation_deg, grasp[0], grasp_at, rot0),
            "vertical": rot([0.0, 0.0, 1.0], exp.rotation_deg)}[exp.rotation]
    traj = WristTrajectory(tool=c)  # the grasp centre moves on straight lines

    def wrist_at(at: np.ndarray, rot_wh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return wrist_for(grasp[0], at, rot_wh)

    traj.add(0.0, *wrist_at(grasp_at, rot0), "close").add(d["close"], *wrist_at(grasp_at, rot0), "close")
    carried = exp.start.carry(traj, exp, wrist_at, grasp_at, rot0, turn)  # lift and transport, or the coins in the air
    traj.add(d["hold"], *wrist_at(carried, turn @ rot0), "hold")
    end, place_target = exp.ending.finish(traj, exp, obj, wrist_at, carried, turn @ rot0, turn @ obj_rot)
    traj.add(d["open"], *wrist_at(end, turn @ rot0), "open")
    traj.add(d["retreat"], *wrist_at(end + [0.0, 0.0, exp.retreat_height], turn @ rot0), "retreat")
    return traj, centre, place_target


def retreat(exp, pos: np.ndarray, quat: np.ndarray, push: np.ndarray) -> WristTrajectory:
    """The move after a release, from the wrist at (``pos``, ``quat``): straight up by ``exp.retreat_height``,
    after backing off by ``exp.backoff`` along ``push``, the net force with which the prop still pushes
    the fingertips touching it, where it exceeds ``exp.backoff_force``: lifting straight up dragged the
    prop along (thrown); a weaker push has no reliable direction (backing off swept the fingers into the can)."""
    d = exp.durations
    traj = WristTrajectory().add(0.0, pos, quat, "retreat")
    if np.linalg.norm(push) > exp.backoff_force:
        pos = pos + exp.backoff * push / np.linalg.norm(push)
        traj.add(d["backoff"], pos, quat, "retreat")
    traj.add(d["retreat"], pos + [0.0, 0.0, exp.retreat_height], quat, "retreat")
    return traj
