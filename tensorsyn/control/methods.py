"""The chapter-4 methods: how the hand's grasp size is commanded in an episode (``conf/force_method/``).

A method is a small strategy the driver (:class:`~tensorsyn.control.ForceExperimentRunner`) calls at
three points: :meth:`~ForceMethod.controller` (the grasp-size controller the policy closes the loop
with, or None: open loop), :meth:`~ForceMethod.fixed_grasp_size` (the open-loop grasp size rule; every
row carries its value as ``g_fixed``) and :meth:`~ForceMethod.inputs` (this step's policy inputs).
A new method is a class here (or anywhere) and a YAML naming it; the runner runs it under its key in
``runner.strategies``, the name the rows and reports group by.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Protocol, Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from tensorsyn.control.grasp_size import GraspSizeController
from tensorsyn.control.keys import FINGERTIP_FORCE, FINGERTIP_ROTATION, GRASP_SIZE, RELEASE_ENABLED
from tensorsyn.control.world import ForceWorld

# no release test while closing or lifting: at lift-off the support still carries the prop, which is
# exactly the release signature (support from below) of thesis 4.2.3
NO_RELEASE_PHASES = ("close", "lift", "let_go")


class ForceMethod(Protocol):
    def controller(self, factory: Callable[..., GraspSizeController], n_tips: int, tips: Sequence[int]) -> GraspSizeController | None:
        """The controller built from ``factory`` (a partial :class:`GraspSizeController`), None for an open loop."""

    def fixed_grasp_size(self, recorded: float, g_min: float) -> float:
        """The open loop's grasp size from the ``recorded`` grasp's squeeze below contact and the tightest ``g_min``."""

    def inputs(self, td: TensorDictBase, world: ForceWorld, observation: Mapping[str, Any], sizes: Mapping[str, float]) -> bool:
        """Set this step's policy inputs in ``td``; True while the hand opens on a fixed schedule
        (the release time counts from the first such step)."""


class Feedback:
    """The tactile grasp-size controller (thesis 4.2.3) closes the loop on the fingertip forces;
    ``release``: with its release logic (``feedback``), or the same controller without it (``no_release``)."""

    def __init__(self, release: bool):
        self.release = bool(release)

    def controller(self, factory, n_tips, tips):
        # the limits are the episode's (set_limits once the latent's family is known)
        return factory(n_tips=n_tips, tips=tips, g_min=0.0, g_max=1.0, release=self.release)

    def fixed_grasp_size(self, recorded: float, g_min: float) -> float:
        return recorded

    def inputs(self, td, world, observation, sizes) -> bool:
        td.set(RELEASE_ENABLED, torch.tensor([world.phase not in NO_RELEASE_PHASES]))
        td.set(FINGERTIP_FORCE, torch.as_tensor(np.asarray(observation["fingertip_force"], dtype=float)).reshape(1, -1, 3))
        td.set(FINGERTIP_ROTATION, torch.as_tensor(np.asarray(observation["fingertip_rotation"], dtype=float)).reshape(1, -1, 3, 3))
        return False


class OpenLoop:
    """No force feedback (``open_loop``): a fixed grasp size from the dataset, the recorded grasp's
    squeeze (commanded minus measured aperture) below the contact aperture g_c; the hand closes to it
    at a constant rate over the ``close`` phase and opens to g_max at the recorded ``open`` waypoint."""

    def controller(self, factory, n_tips, tips):
        return None

    def fixed_grasp_size(self, recorded: float, g_min: float) -> float:
        return recorded

    def inputs(self, td, world, observation, sizes) -> bool:
        opening = world.clock >= world.open_time()
        closing = min(1.0, world.clock / world.experiment.durations["close"])  # the recorded closing motion
        g = sizes["g_max"] if opening else sizes["g_open"] + closing * (sizes["g_fixed"] - sizes["g_open"])
        td.set(GRASP_SIZE, torch.tensor([g], dtype=torch.float64))
        return opening


class TightOpenLoop(OpenLoop):
    """The open loop at the tightest grasp size the controller may command, g_min (``open_loop_tight``)."""

    def fixed_grasp_size(self, recorded: float, g_min: float) -> float:
        return g_min
