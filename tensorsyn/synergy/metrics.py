"""Evaluation of synergy models: reconstruction error and latent-space smoothness (thesis 3.1.1).

Both report degrees, the unit of the thesis' Figure 3.5 and Tables 3.1-3.2, over a chosen set of
joints: by default the hand's independent ones (:func:`metric_joints`), so a joint held fixed or one
that only follows its driver is not counted as error or motion.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Sequence

import torch
from tensordict import TensorDictBase

from tensorsyn.synergy.base import SynergyModel
from tensorsyn.synergy.keys import POSTURE

MAX_GRID_VERTICES = 2**20
JOINT_SETS = ("independent", "all")  # evaluation.joints (conf/evaluation/chapter3.yaml)


def metric_joints(hand, which: str = "independent") -> list[int]:
    """Posture indices the metrics are taken over: ``independent`` (the hand's
    :attr:`~tensorsyn.hands.HandSpec.independent_joints`, the thesis' joint space) or ``all`` (every
    entry of the posture vector, fixed and coupled joints included)."""
    if which == "independent":
        return list(hand.independent_joints)
    if which == "all":
        return list(range(len(hand.joints)))
    raise ValueError(f"evaluation.joints={which!r}: expected one of {list(JOINT_SETS)}")


@dataclass(frozen=True)
class ReconstructionError:
    """``mse``: mean over grasps of the squared Euclidean joint-space error, deg^2.

    This is the thesis' definition (3.1.1: Euclidean norm between the original and the
    reconstructed posture, then the mean squared error over the dataset) and what Figure 3.5 plots,
    over the evaluated joints; for PCA on all joints it equals the sum of the dropped eigenvalues of
    the posture covariance. ``joint_rmse`` = sqrt(mse / evaluated joints): the typical error of one
    joint, degrees.
    """

    mse: float
    joint_rmse: float


@dataclass(frozen=True)
class Smoothness:
    """Mean and standard deviation over grid vertices of the vertex smoothness s_i, degrees.

    For a conditioned model both are averaged over the distinct condition values (thesis 3.2.2).
    """

    mean: float
    std: float
    grid_size: int
    n_conditions: int


@torch.no_grad()
def reconstruction_error(model: SynergyModel, td: TensorDictBase, joints: Sequence[int] | None = None
                         ) -> ReconstructionError:
    """Encode every grasp of ``td`` (with its own condition), decode its mean latent point, compare
    on ``joints`` (posture indices; None: all)."""
    posture = td.get(POSTURE).to(torch.float32)
    condition = model.condition_of(td)
    loc = model.encode(posture, condition)[0]
    diff = model.decode(loc, condition) - posture
    if joints is not None:
        diff = diff[..., list(joints)]
    error = torch.rad2deg(diff).pow(2).sum(-1).mean()
    return ReconstructionError(mse=float(error), joint_rmse=float((error / diff.shape[-1]).sqrt()))


def latent_grid(low: torch.Tensor, high: torch.Tensor, n: int) -> torch.Tensor:
    """[n, ..., n, d] Cartesian grid of n points per axis spanning the box [low, high] (inclusive)."""
    axes = [torch.linspace(float(lo), float(hi), n) for lo, hi in zip(low, high)]
    return torch.stack(torch.meshgrid(*axes, indexing="ij"), dim=-1)


def grid_smoothness(postures: torch.Tensor, grid_dims: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-grid (mean, std) over vertices of s_i = mean_j |q_i - q_j|_2 over the grid neighbours j.

    ``postures`` [..., n, ..., n, n_joints] decoded at a grid with ``grid_dims`` axes (the leading
    dims are independent grids, e.g. one per condition). Neighbours are the 3^d - 1 adjacent
    vertices (8 in 2-D); vertices on an edge or corner average over the neighbours they have.
    """
    batch_dims = postures.ndim - grid_dims - 1
    grid_shape = postures.shape[batch_dims:-1]
    total = postures.new_zeros(postures.shape[:-1])
    count = postures.new_zeros(grid_shape)
    # Each neighbour pair once: offsets whose first non-zero entry is +1; the distance counts for both ends.
    for offset in itertools.product((-1, 0, 1), repeat=grid_dims):
        if next((o for o in offset if o), 0) != 1:
            continue
        here = (Ellipsis,) + tuple(slice(max(-o, 0), n - max(o, 0)) for o, n in zip(offset, grid_shape))
        there = (Ellipsis,) + tuple(slice(max(o, 0), n - max(-o, 0)) for o, n in zip(offset, grid_shape))
        d = (postures[here + (slice(None),)] - postures[there + (slice(None),)]).norm(dim=-1)
        total[here] += d
        total[there] += d
        count[here] += 1
        count[there] += 1
    s = (total / count).flatten(batch_dims)
    return s.mean(-1), s.std(-1, correction=0)


@torch.no_grad()
def smoothness(model: SynergyModel, td: TensorDictBase | None = None, n: int = 5,
               joints: Sequence[int] | None = None) -> Smoothness:
    """Thesis 3.1.1 smoothness on an n x n grid over the bounding box of ``td``'s encoded grasps,
    distances over ``joints`` (posture indices; None: all).

    Without ``td`` the model's training-set box and distinct training conditions are used. A
    conditioned model decodes the whole grid once per distinct condition value (all in one call)
    and the per-condition mean and std are averaged. Degrees.
    """
    if n < 2:
        raise ValueError(f"the smoothness grid needs at least 2 points per axis; got n={n}")
    if n**model.latent_dim > MAX_GRID_VERTICES:
        raise ValueError(f"a {n}^{model.latent_dim} grid is too large; smoothness is meant for 2-D latents")
    if td is None:
        low, high, conditions = model.latent_low, model.latent_high, model.condition_values
    else:
        condition = model.condition_of(td)
        loc = model.encode(td.get(POSTURE).to(torch.float32), condition)[0]
        low, high = loc.min(0).values, loc.max(0).values
        conditions = torch.unique(condition, dim=0) if model.conditioned else None
    grid = latent_grid(low, high, n)
    if model.conditioned:
        grid = grid.expand(len(conditions), *grid.shape)
        conditions = conditions.reshape(len(conditions), *[1] * model.latent_dim, -1)
    postures = torch.rad2deg(model.decode(grid, conditions))
    if joints is not None:
        postures = postures[..., list(joints)]
    mean, std = grid_smoothness(postures, model.latent_dim)
    return Smoothness(float(mean.mean()), float(std.mean()), n, len(conditions) if model.conditioned else 1)
