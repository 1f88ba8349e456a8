"""A simulated person's hand on the object: an external wrench, for handovers (thesis 4.3.3).

While engaged (weight ``s`` ramps 0 -> 1 over ``ramp`` seconds, or 1 -> 0 when letting go) the
person carries ``s`` times the object's weight, pulls it with a critically damped spring towards
the point where they took it plus ``s * push`` metres upwards (grasping from below and pushing up),
and damps its rotation (critically, for the object's mean principal inertia).
"""

from __future__ import annotations

import numpy as np


class Person:
    def __init__(self, push: float = 0.02, frequency: float = 3.0, ramp: float = 0.5):
        if ramp <= 0 or frequency <= 0:
            raise ValueError(f"person: ramp={ramp} and frequency={frequency} must be positive")
        self.push, self.omega, self.ramp = float(push), 2 * np.pi * float(frequency), float(ramp)
        self.reset()

    def reset(self) -> None:
        self._since, self._engaged, self._anchor, self._s0 = None, False, None, 0.0

    def engage(self, t: float, anchor: np.ndarray) -> None:
        """Take the object at ``anchor`` (world position) from time ``t``."""
        if not self._engaged:
            self._s0, self._since, self._engaged, self._anchor = self.weight(t), t, True, np.array(anchor, dtype=float)

    def let_go(self, t: float) -> None:
        if self._engaged:
            self._s0, self._since, self._engaged = self.weight(t), t, False

    def hold(self, pos: np.ndarray) -> None:
        """Start the episode already holding the object still at ``pos`` (its push already given)."""
        self._s0, self._since, self._engaged = 1.0, -np.inf, True
        self._anchor = np.array(pos, dtype=float) - np.array([0.0, 0.0, self.push])

    @property
    def engaged(self) -> bool:
        return self._engaged

    @property
    def target(self) -> np.ndarray | None:
        return None if self._anchor is None else self._anchor + np.array([0.0, 0.0, self.push])

    def weight(self, t: float) -> float:
        if self._since is None:
            return 0.0
        a = min(1.0, (t - self._since) / self.ramp)
        return self._s0 + a * ((1.0 if self._engaged else 0.0) - self._s0)

    def wrench(self, t: float, mass: float, inertia: float, gravity: np.ndarray, pos: np.ndarray, vel: np.ndarray,
               angvel: np.ndarray) -> np.ndarray:
        """[6] world force and torque on the object at time ``t``."""
        s = self.weight(t)
        if s == 0.0:
            return np.zeros(6)
        goal = self._anchor + np.array([0.0, 0.0, s * self.push])
        force = s * (-mass * gravity + mass * self.omega ** 2 * (goal - pos) - 2 * mass * self.omega * vel)
        return np.concatenate([force, -s * 2 * self.omega * inertia * angvel])
