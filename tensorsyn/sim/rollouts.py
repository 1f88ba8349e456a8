"""Plumbing shared by the batched physics checks (dataset verification, regrasp execution, grasp
generation): a persistent ``mujoco.rollout.Rollout`` and the gravity-off model copy."""

from __future__ import annotations

import copy

import mujoco
from mujoco import rollout


def weightless(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` with gravity off. Gravity is a model option, not state, so a rollout's
    gravity-off phase (fingers closing on a floating object) needs its own model (SIM_NOTES)."""
    out = copy.copy(model)
    out.opt.gravity[:] = 0.0
    return out


class RolloutOwner:
    """Holds one persistent ``mujoco.rollout.Rollout`` (``self._runner``, ``nthread`` threads, one
    per ``MjData`` passed); ``close()`` it, or use the owner as a context manager."""

    def __init__(self, nthread: int):
        self._runner = rollout.Rollout(nthread=nthread)

    def close(self) -> None:
        self._runner.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
