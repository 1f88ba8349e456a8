"""A pre-recorded wrist trajectory: timed waypoints (position + unit quaternion), played on a mocap body.

Orientations interpolate by slerp between consecutive waypoints and the ``tool`` point (a point
fixed in the wrist frame, e.g. the grasp centre) moves on the straight line between the waypoints'
tool positions; the wrist pose follows from both. Interpolating the wrist position itself would
swing the grasp centre, 30-40 cm ahead of the Shadow mount, off its path by up to
|tool| (1 - cos(angle / 2)) during a turn: 4.8 cm down into the place support for a 90 degree turn.
Before the first and after the last waypoint the pose is held.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tensorsyn.rotations import quat_rotate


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
