"""Regrasp trajectories by linear interpolation in the synergy space (thesis 3.1.4, 3.2.3).

The tensor functions are the fast path (a 10-step trajectory is a handful of small tensor ops);
``RegraspTrajectory`` wraps them for TensorDict pipelines and batches over pairs of grasps.
"""

from __future__ import annotations

from typing import Mapping

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.contracts import KeyContract, check_present, check_width, make_accepted_keys
from tensorsyn.synergy.base import SynergyModel
from tensorsyn.synergy.conditioner import Conditioner
from tensorsyn.synergy.keys import CONDITION, POSTURE, TRAJECTORY

STEPS = 10  # thesis 3.2.3
ANCHORS = ("start", "both", "none")


def _lerp(start: torch.Tensor, goal: torch.Tensor, steps: int) -> torch.Tensor:
    """[..., steps, d]: ``steps`` evenly spaced points from start to goal, both included."""
    w = torch.linspace(0.0, 1.0, steps, dtype=start.dtype).unsqueeze(-1)
    start = start.unsqueeze(-2)
    return start + w * (goal.unsqueeze(-2) - start)


def joint_interpolation(start: torch.Tensor, goal: torch.Tensor, steps: int = STEPS) -> torch.Tensor:
    """The baseline: interpolate the joint angles directly. [..., steps, n_joints]."""
    return _lerp(start, goal, steps)


@torch.no_grad()
def interpolate(
    model: SynergyModel,
    start: torch.Tensor,
    goal: torch.Tensor,
    start_condition: torch.Tensor | None = None,
    goal_condition: torch.Tensor | None = None,
    *,
    steps: int = STEPS,
    condition: torch.Tensor | None = None,
    anchor: str = "none",
) -> torch.Tensor:
    """Regrasp trajectory [..., steps, n_joints] from posture ``start`` to ``goal`` (radians).

    Each endpoint is encoded with its own condition (mean latent point), the latent segment is
    sampled at ``steps`` points including both ends, and every point is decoded with
    ``condition`` (default ``start_condition``; e.g. the start's with a smaller object size).
    Conditions are ignored by unconditioned models.

    ``anchor`` says where the decoded path is pinned to the given postures. ``"none"`` (the
    default): the decoded points D(z_k), thesis 3.1.4; the first waypoint D(E(start)) is a jump of
    the start's reconstruction error away from the grasp the hand holds. ``"start"``: waypoint k gets
    (1 - k/(steps-1)) r_start added, r = q - D(E(q)) the start's reconstruction residual (decoded with
    its own condition): the trajectory starts at ``start`` and blends into the decoded path, which it
    follows to the model's own decoding of the goal. ``"both"``: the goal's residual is blended in
    too (k/(steps-1) r_goal), so it also ends at ``goal``; for a linear model (PCA) this is exactly
    joint interpolation, and a model differs from it only by the curvature of its decoded path.
    Each step is the decoded path's step plus the same share of the residuals.

    Cost: one encode of the two ends and one decode of the path; an end's residual reuses the path's
    own first / last point when that point was decoded with the end's condition (``condition``
    left None), so anchoring adds a decode only under a decode-condition offset.
    """
    if anchor not in ANCHORS:
        raise ValueError(f"regrasp.anchor={anchor!r}: expected one of {list(ANCHORS)}")
    pair_condition = None
    if model.conditioned and start_condition is not None and goal_condition is not None:
        pair_condition = torch.stack((start_condition, goal_condition))
    ends = torch.stack((start, goal))
    z = model.encode(ends, pair_condition)[0]
    own = condition is None  # the path is decoded with the start's own condition
    condition = start_condition if own else condition
    path = model.decode(_lerp(z[0], z[1], steps), None if condition is None else condition.unsqueeze(-2))
    if anchor == "none":
        return path
    decoded_start = path[..., 0, :] if own or not model.conditioned else model.decode(z[0], start_condition)
    residual_start = start - decoded_start
    residual_goal = torch.zeros_like(residual_start)
    if anchor == "both":
        same_goal_condition = not model.conditioned or (own and (goal_condition is None or start_condition is None
                                                                 or torch.equal(start_condition, goal_condition)))
        residual_goal = goal - (path[..., -1, :] if same_goal_condition else model.decode(z[1], goal_condition))
    return path + _lerp(residual_start, residual_goal, steps)


class RegraspTrajectory(KeyContract, TensorDictModuleBase):
    """TensorDict module: ("start", posture/condition keys), ("goal", ...) -> ``trajectory``.

    ``start`` and ``goal`` are dataset rows (batch [B]); ``trajectory`` is [B, steps, n_joints].
    The decode condition is the start grasp's, with ``condition_offset`` added per condition key
    (``{"object_size": -0.5}`` reproduces the firmer regrasps of thesis 3.2.3). ``model=None``
    gives the joint-space interpolation baseline. ``anchor``: see :func:`interpolate`.
    ``set_keys`` remaps ``start``, ``goal``, ``trajectory``, and ``posture`` and each condition key
    (by its name) inside start and goal; the conditions pass the model's conditioner checks.
    """

    def __init__(
        self, model: SynergyModel | None, steps: int = STEPS, condition_offset: Mapping[str, float] | None = None,
        anchor: str = "none",
    ):
        super().__init__()
        if anchor not in ANCHORS:
            raise ValueError(f"regrasp.anchor={anchor!r}: expected one of {list(ANCHORS)}")
        self.model = model
        self.anchor = anchor
        self.steps = int(steps)
        self.condition_offset = dict(condition_offset or {})
        self.condition_keys = list(model.condition_keys) if model is not None else []
        keys = [POSTURE] + self.condition_keys
        if self.condition_offset and (model is None or not model.conditioned):
            raise ValueError("condition_offset needs a conditioned model")
        unknown = sorted(set(self.condition_offset) - set(keys))
        if unknown:
            raise ValueError(f"condition offsets {unknown} are not condition keys {model.condition_keys}")
        self._init_keys(make_accepted_keys({"start": "start", "goal": "goal", "posture": POSTURE,
                                            **{k: k for k in self.condition_keys}, "trajectory": TRAJECTORY}))

    def _row_keys(self) -> list:
        """The keys read inside ``start`` and ``goal``: posture, then the condition keys."""
        return [self.tensor_keys.posture] + [getattr(self.tensor_keys, k) for k in self.condition_keys]

    def _keys_in_out(self):
        k = self.tensor_keys
        return [_join(end, key) for end in (k.start, k.goal) for key in self._row_keys()], [k.trajectory]

    def _conditioner(self, offset: Mapping[str, float] | None = None) -> Conditioner:
        """The model's conditioner (width, one-hot and trained-range checks) reading this module's keys."""
        k = self.tensor_keys
        conditioner = Conditioner(self.condition_keys, offset, self.model.dims["condition_sizes"], self.model.condition_ranges)
        return conditioner.set_keys(**{c: getattr(k, c) for c in self.condition_keys})

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        k = self.tensor_keys
        check_present(tensordict, self.in_keys, "RegraspTrajectory")
        start, goal = tensordict.get(k.start), tensordict.get(k.goal)
        n_joints = start.get(k.posture).shape[-1] if self.model is None else self.model.hand.n_joints
        start_posture, goal_posture = (check_width(end, k.posture, n_joints, "joint angles, radians", f"RegraspTrajectory {name}")
                                       for end, name in ((start, k.start), (goal, k.goal)))
        if self.model is None:
            trajectory = joint_interpolation(start_posture, goal_posture, self.steps)
        elif not self.model.conditioned:
            trajectory = interpolate(self.model, start_posture, goal_posture, steps=self.steps, anchor=self.anchor)
        else:
            rows = self._row_keys()[1:]
            conditioner = self._conditioner()
            start_condition, goal_condition = (conditioner(end.select(*rows)).get(CONDITION) for end in (start, goal))
            trajectory = interpolate(
                self.model,
                start_posture,
                goal_posture,
                start_condition,
                goal_condition,
                steps=self.steps,
                condition=(self._conditioner(self.condition_offset)(start.select(*rows)).get(CONDITION)
                           if self.condition_offset else None),
                anchor=self.anchor,
            )
        return tensordict.set(k.trajectory, trajectory)


def _join(outer, inner) -> tuple:
    """The nested key ``inner`` under ``outer``."""
    as_tuple = lambda key: (key,) if isinstance(key, str) else tuple(key)  # noqa: E731
    return as_tuple(outer) + as_tuple(inner)
