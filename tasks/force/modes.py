"""How an experiment starts and ends (``conf/force_experiment/start/``, ``conf/force_experiment/ending/``).

A start (:class:`TableStart`, :class:`PersonStart`) says where the prop waits for the hand, what the
wrist does after the hand has closed on it and whether the person holds it at first; an ending
(:class:`PlaceEnding`, :class:`HandoverEnding`) where the wrist takes it, with or without a
support there, and what counts as on target. :class:`~tasks.force.task.ForceTask` builds the
supports they ask for, :func:`tasks.force.waypoints.plan` asks them for their waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from tasks.force.seating import lowest_point

WristAt = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]  # (object centre, hand rotation) -> wrist pose


class Start(Protocol):
    """What :class:`~tasks.force.task.ForceTask` and :func:`~tasks.force.waypoints.plan` ask of a start."""

    support_height: float    # m: the pick support the task builds (0: none)

    def check(self, exp) -> None: ...
    def centre(self, obj, obj_rot: np.ndarray) -> np.ndarray: ...
    def carry(self, traj, exp, wrist_at: WristAt, grasp_at: np.ndarray, rot0: np.ndarray, turn: np.ndarray) -> np.ndarray: ...
    def begin(self, person, centre: np.ndarray) -> None: ...


class Ending(Protocol):
    """What :class:`~tasks.force.task.ForceTask` and :func:`~tasks.force.waypoints.plan` ask of an ending."""

    support_height: float    # m: the place support the task builds (0: none)

    def finish(self, traj, exp, obj, wrist_at: WristAt, carried: np.ndarray, rot: np.ndarray,
               obj_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]: ...
    def on_target(self, place_target, person_target, let_go: np.ndarray, final: np.ndarray, place_tolerance: float,
                  handover_tolerance: float) -> bool: ...


@dataclass
class TableStart:
    """Pick from a support ``height`` tall (the fingers clear the table): lift by ``lift_height``, then
    carry the prop by the experiment's ``place_offset`` (turning it)."""

    height: float
    lift_height: float

    @property
    def support_height(self) -> float:
        """The pick support the task builds."""
        return self.height

    def check(self, exp) -> None:
        if exp.coins:
            raise ValueError(f"experiment {exp.name!r}: coins need a prop held in the air "
                             f"(start: tasks.force.modes.PersonStart, conf/force_experiment/start/person.yaml)")

    def centre(self, obj, obj_rot: np.ndarray) -> np.ndarray:
        """The prop's start centre (world), resting on the support."""
        return np.array([0.0, 0.0, self.height + lowest_point(obj, obj_rot)])

    def carry(self, traj, exp, wrist_at: WristAt, grasp_at: np.ndarray, rot0: np.ndarray, turn: np.ndarray) -> np.ndarray:
        """Append the waypoints after the close; returns where the prop is carried to."""
        d = exp.durations
        lifted = grasp_at + [0.0, 0.0, self.lift_height]
        carried = lifted + np.asarray(exp.place_offset, dtype=float)
        traj.add(d["lift"], *wrist_at(lifted, rot0), "lift")
        traj.add(d["transport"], *wrist_at(carried, turn @ rot0), "transport")
        return carried

    def begin(self, person, centre: np.ndarray) -> None:
        """Nobody holds the prop at the start."""


@dataclass
class PersonStart:
    """Handed over in the air at ``air_height``: the person holds the prop still until the hand has
    closed, then lets go; the experiment's coins are poured in where the hand took it."""

    air_height: float
    support_height = 0.0

    def check(self, exp) -> None:
        """Any payload may be poured into a prop held in the air."""

    def centre(self, obj, obj_rot: np.ndarray) -> np.ndarray:
        return np.array([0.0, 0.0, self.air_height])

    def carry(self, traj, exp, wrist_at: WristAt, grasp_at: np.ndarray, rot0: np.ndarray, turn: np.ndarray) -> np.ndarray:
        d = exp.durations
        traj.add(d["let_go"], *wrist_at(grasp_at, rot0), "let_go")
        for i in range(exp.coins):
            traj.add(d["coin"], *wrist_at(grasp_at, rot0), f"coin_{i + 1}")
        return grasp_at

    def begin(self, person, centre: np.ndarray) -> None:
        """The person holds the prop at its start centre."""
        person.hold(centre)


@dataclass
class PlaceEnding:
    """Set the prop down on a support ``support_height`` tall under the place point (0: the table),
    the recorded descent ending ``press_depth`` below first contact."""

    support_height: float
    press_depth: float

    def finish(self, traj, exp, obj, wrist_at: WristAt, carried: np.ndarray, rot: np.ndarray,
               obj_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Append the waypoint that ends the carry, hand at ``rot``, prop at ``obj_rot``; returns
        (where the prop is let go, the place target)."""
        drop = carried[2] - lowest_point(obj, obj_rot) - self.support_height + self.press_depth
        end = carried - [0.0, 0.0, drop]
        target = carried - [0.0, 0.0, drop - self.press_depth]
        traj.add(exp.durations["place"], *wrist_at(end, rot), "place")
        return end, target

    def on_target(self, place_target, person_target, let_go: np.ndarray, final: np.ndarray, place_tolerance: float,
                  handover_tolerance: float) -> bool:
        """The hand let go of the prop (its position ``let_go`` at the last hand contact) within
        ``place_tolerance`` of the target, and at the end (``final``) it still rests at the
        support's height: the chips can, placed lying on its side, rolls on at 2 cm/s after the
        fingers brush it on their way up (no rolling resistance in the contact), which is not a
        misplacement."""
        return (float(np.linalg.norm(let_go - place_target)) < place_tolerance
                and abs(float(final[2] - place_target[2])) < place_tolerance)


@dataclass
class HandoverEnding:
    """Hold the prop where it was carried for the person to take it (:class:`tasks.force.person.Person`)."""

    support_height = 0.0

    def finish(self, traj, exp, obj, wrist_at: WristAt, carried: np.ndarray, rot: np.ndarray,
               obj_rot: np.ndarray) -> tuple[np.ndarray, None]:
        traj.add(exp.durations["handover"], *wrist_at(carried, rot), "handover")
        return carried, None

    def on_target(self, place_target, person_target, let_go: np.ndarray, final: np.ndarray, place_tolerance: float,
                  handover_tolerance: float) -> bool:
        """At the end the prop is where the person took it."""
        return person_target is not None and float(np.linalg.norm(final - person_target)) < handover_tolerance
