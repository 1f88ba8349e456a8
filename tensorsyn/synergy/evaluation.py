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
from tensorsyn.synergy.base import SynergyModel  # noqa: E402
from tensorsyn.synergy.metrics import latent_grid, reconstruction_error, smoothness  # noqa: E402


def evaluate(model: SynergyModel, td: TensorDictBase, grids=(5, 15, 25)) -> dict[str, float]:
    """Flat metric dict: reconstruction mse (deg^2), joint rmse (deg), smoothness mean/std per grid."""
    rec = reconstruction_error(model, td)
    out = {"reconstruction_mse_deg2": rec.mse, "joint_rmse_deg": rec.joint_rmse}
    if model.latent_dim == 2:
        for n in grids:
            s = smoothness(model, td, n)
            out[f"smoothness_mean_n{n}"], out[f"smoothness_std_n{n}"] = s.mean, s.std
    return out


def latent_scatter(model: SynergyModel, td: TensorDictBase, grasp_types: list[str], path: Path) -> Path:
    """The encoded dataset in the 2-D latent space, coloured by grasp type (thesis Figure 3.1a);
    ``grasp_types`` is the one-hot's vocabulary (the dataset manifest's)."""
    z = model.encode(td.get(schema.POSTURE), model.condition_of(td))[0].detach().numpy()
    types = np.asarray(schema.decode(td.get(schema.GRASP_TYPE), grasp_types))
    fig, ax = plt.subplots(figsize=(5, 4.5))
    for t in dict.fromkeys(types.tolist()):
        ax.scatter(*z[types == t].T, s=10, label=t)
    ax.set(xlabel="z1", ylabel="z2", title=f"{model.name}: latent space")
    ax.legend(fontsize=7, markerscale=1.5)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def decoded_grid(model: SynergyModel, td: TensorDictBase, render, path: Path, n: int = 5) -> Path:
    """Postures decoded from an n x n grid over the encoded dataset's box (thesis Figure 3.6).

    A conditioned model decodes with the dataset's most common condition. ``render`` maps postures
    [B, n_joints] to images [B, H, W, 3]."""
    condition = model.condition_of(td)
    z = model.encode(td.get(schema.POSTURE), condition)[0].detach()
    grid = latent_grid(z.min(0).values, z.max(0).values, n).reshape(-1, 2)
    if condition is not None:
        values, counts = condition.unique(dim=0, return_counts=True)
        condition = values[counts.argmax()].expand(len(grid), -1)
    with torch.no_grad():
        postures = model.decode(grid, condition).numpy()
    images = render(postures)
    h, w = images.shape[1:3]
    # Row 0 at the top is the largest z2, so the picture reads like the latent scatter.
    tiles = images.reshape(n, n, h, w, 3).transpose(1, 0, 2, 3, 4)[::-1]
    mosaic = tiles.transpose(0, 2, 1, 3, 4).reshape(n * h, n * w, 3)
    plt.imsave(path, mosaic)
    return path
