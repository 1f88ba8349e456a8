"""What the chapter-4 driver needs of a world: the members :class:`~tensorsyn.control.ForceExperimentRunner`
uses, declared once. ``tasks.force.ForceTask`` is one; this module never imports it (tensorsyn does not
depend on tasks/), and a test's stand-in need only provide what the code path it drives reads.
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np
import torch

from tensorsyn.hands import HandSpec
from tensorsyn.objects import ObjectSpec


class FingertipSensing(Protocol):
    """The world's fingertip sensors, as far as the controller is sized by them."""

    n_tips: int


class ForceExperimentSpec(Protocol):
    """One experiment as the driver reads it (``tasks.force.ForceExperiment``)."""

    name: str
    squeeze: float | None           # m the pads must close below the prop's width; None: the runner's
    durations: dict[str, float]     # phase -> s (the driver reads ``close``)


@runtime_checkable
class ForceWorld(Protocol):
    """A force experiment's world on one prop: a composer task whose wrist follows waypoints while
    the driver commands the hand (actuator targets) and reads what it needs to score the episode."""

    obj: ObjectSpec
    experiment: ForceExperimentSpec
    sensors: FingertipSensing
    grasp_tips: Sequence[int]       # indices of the sensed fingertips the grasp type uses

    @property
    def hand(self) -> HandSpec: ...

    # set-up
    def environment(self, seed: int) -> Any:
        """The dm-control environment of an episode (``reset``, ``step``, ``physics``, ``random_state``)."""

    def set_grasp(self, posture: torch.Tensor, grasp_type: str, obj_quat: np.ndarray, start_posture: torch.Tensor) -> None:
        """The next episode's grasp (where the fingers meet the prop) and the joints it starts at."""

    def squeeze_misalignment(self, posture: torch.Tensor, grasp_type: str, obj_quat: np.ndarray) -> float:
        """Degrees by which the thumb's contact normal fails to oppose the fingers' on the seated prop."""

    def penetration(self, physics) -> float:
        """Deepest hand-prop penetration (m) now."""

    # the trajectory clock
    @property
    def phase(self) -> str: ...

    @property
    def clock(self) -> float:
        """Trajectory time (s): stops while paused."""

    @property
    def time(self) -> float:
        """Episode time (s)."""

    @property
    def carried_phases(self) -> set[str]: ...

    def open_time(self) -> float:
        """Trajectory time at which an open-loop hand opens."""

    def done(self) -> bool: ...

    # driving
    def posture_to_ctrl(self, posture: np.ndarray) -> np.ndarray:
        """The hand action holding ``posture``."""

    def pause(self, paused: bool) -> None:
        """Stop (or resume) the wrist while the hand releases."""

    def retreat(self, physics) -> None:
        """The prop is released: move the wrist away from it."""

    # scoring
    def measure(self, physics) -> dict[str, Any]:
        """Noise-free measurements: ``f_n``, ``f_t``, ``tip_normals``, ``pos_in_hand``, ``object_pos``,
        ``speed``, ``contact``, ``mass``."""

    def diverged(self, physics) -> bool: ...

    def on_target(self, let_go: np.ndarray, final: np.ndarray, place_tolerance: float, handover_tolerance: float) -> bool:
        """Whether the prop was placed (or handed over) where the experiment puts it."""

    def tracking_error(self) -> dict[str, float]:
        """Extra row metrics of the wrist (an arm's tracking error); empty where it follows exactly."""
