"""The Chapter 3 evaluation of one trained model: reconstruction error, smoothness, figures."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tensordict import TensorDictBase  # noqa: E402

from tensorsyn.data import schema  # noqa: E402
from tensorsyn.plotting import save_figure  # noqa: E402
from tensorsyn.synergy.base import SynergyModel  # noqa: E402
from tensorsyn.synergy.metrics import latent_grid, metric_joints, reconstruction_error, smoothness  # noqa: E402


def evaluate(model: SynergyModel, td: TensorDictBase, hand, grids=(5, 15, 25), joints: str = "independent") -> dict:
    """Flat metric dict: reconstruction mse (deg^2), joint rmse (deg), smoothness mean/std per grid,
    over ``hand``'s joint set ``joints`` (:func:`~tensorsyn.synergy.metrics.metric_joints`), which is
    recorded with its size so a report never mixes the sets."""
    index = metric_joints(hand, joints)
    rec = reconstruction_error(model, td, index)
    out = {"joints": joints, "n_metric_joints": len(index), "n_posture_entries": len(hand.joints),
           "reconstruction_mse_deg2": rec.mse, "joint_rmse_deg": rec.joint_rmse}
    if model.latent_dim == 2:
        for n in grids:
            s = smoothness(model, td, n, index)
            out[f"smoothness_mean_n{n}"], out[f"smoothness_std_n{n}"] = s.mean, s.std
    return out


def _model_label(model: SynergyModel, seed: int | None) -> str:
    """``cvae (seed 3)``: what a sweep varies, for a figure's title."""
    return model.name + ("" if seed is None else f" (seed {seed})")


def latent_scatter(model: SynergyModel, td: TensorDictBase, grasp_types: list[str], path: Path,
                   seed: int | None = None) -> Path:
    """The encoded dataset in the 2-D latent space, coloured by grasp type (thesis Figure 3.1a);
    ``grasp_types`` is the one-hot's vocabulary (the dataset manifest's), ``seed`` the training seed."""
    z = model.encode(td.get(schema.POSTURE), model.condition_of(td))[0].detach().numpy()
    types = np.asarray(schema.decode(td.get(schema.GRASP_TYPE), grasp_types))
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for t in dict.fromkeys(types.tolist()):
        ax.scatter(*z[types == t].T, s=10, label=t)
    ax.set(xlabel="latent z1 (unitless)", ylabel="latent z2 (unitless)",
           title=f"{_model_label(model, seed)}: the dataset's {len(z)} grasps in the latent space")
    ax.legend(fontsize=7, markerscale=1.5, title="grasp type", title_fontsize=7, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0)  # outside the axes: never over the points
    return save_figure(fig, path, dpi=120)


def describe_condition(model: SynergyModel, td: TensorDictBase, row: int, grasp_types: list[str]) -> str:
    """``grasp_type=tripod, object_size=0.5``: the model's condition keys at grasp ``row`` of ``td``."""
    names = {schema.GRASP_TYPE: grasp_types, schema.OBJECT_SHAPE: schema.OBJECT_SHAPES}
    parts = []
    for key in model.condition_keys:
        value = td.get(key)[row]
        parts.append(f"{key}={names[key][int(value.argmax())]}" if key in names else f"{key}={float(value):.3g}")
    return ", ".join(parts)


def decoded_grid(model: SynergyModel, td: TensorDictBase, render, path: Path, grasp_types: list[str],
                 n: int = 5, seed: int | None = None) -> Path:
    """Postures decoded from an n x n grid over the encoded dataset's box (thesis Figure 3.6), titled
    with the model and the condition, the latent coordinates on the axes.

    A conditioned model decodes with the dataset's most common condition. ``render`` maps postures
    [B, n_joints] to images [B, H, W, 3]; ``seed`` (the training seed) goes in the title."""
    condition = model.condition_of(td)
    z = model.encode(td.get(schema.POSTURE), condition)[0].detach()
    low, high = z.min(0).values, z.max(0).values
    grid = latent_grid(low, high, n).reshape(-1, 2)
    label = "unconditioned"
    if condition is not None:
        values, inverse, counts = condition.unique(dim=0, return_inverse=True, return_counts=True)
        label = describe_condition(model, td, int((inverse == counts.argmax()).nonzero()[0, 0]), grasp_types)
        condition = values[counts.argmax()].expand(len(grid), -1)
    with torch.no_grad():
        postures = model.decode(grid, condition).numpy()
    images = render(postures)
    h, w = images.shape[1:3]
    # Row 0 at the top is the largest z2, so the picture reads like the latent scatter.
    tiles = images.reshape(n, n, h, w, 3).transpose(1, 0, 2, 3, 4)[::-1]
    mosaic = tiles.transpose(0, 2, 1, 3, 4).reshape(n * h, n * w, 3)
    z1, z2 = (np.linspace(float(low[i]), float(high[i]), n) for i in (0, 1))
    fig, ax = plt.subplots(figsize=(7, 7.4))
    ax.imshow(mosaic)
    ax.set_xticks((np.arange(n) + 0.5) * w, [f"{v:.2f}" for v in z1])
    ax.set_yticks((np.arange(n) + 0.5) * h, [f"{v:.2f}" for v in z2[::-1]])
    ax.set(xlabel="latent z1 (unitless)", ylabel="latent z2 (unitless)",
           title=f"{_model_label(model, seed)}: postures decoded on a {n}x{n} latent grid\ncondition: {label}")
    return save_figure(fig, path, dpi=110)
