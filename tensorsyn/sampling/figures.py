"""Figure 5.6: 6-DoF hand poses around an object, one panel per grasp type, each pose a frame."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from tensorsyn.objects import ObjectSpec
from tensorsyn.runs import atomic_write
from tensorsyn.rotations import quat_conj, quat_rotate

_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")


def hand_frames_in_object(position: torch.Tensor, rotation: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """Hand origins [B, 3] and axes [B, 3, 3] (rows x, y, z) in the object frame, from object poses in the hand frame."""
    inv = quat_conj(rotation.double())
    origin = -quat_rotate(inv, position.double())
    axes = torch.stack([quat_rotate(inv, torch.eye(3, dtype=torch.float64)[k].expand_as(origin)) for k in range(3)], 1)
    return origin.numpy(), axes.numpy()


def _object_outline(ax, obj: ObjectSpec) -> None:
    """The object's surface as a light wireframe (cm)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(-1, 1, 9))
    if obj.shape == "sphere":
        r = obj.size[0]
        x, y, z = r * np.cos(u) * np.sqrt(1 - v ** 2), r * np.sin(u) * np.sqrt(1 - v ** 2), r * v
    elif obj.shape == "cylinder":
        r, h = obj.size
        x, y, z = r * np.cos(u), r * np.sin(u), h * v
    else:
        hx, hy, hz = obj.size
        corners = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        for i in range(8):
            for j in range(i + 1, 8):
                if np.sum(corners[i] != corners[j]) == 1:
                    ax.plot(*(100 * corners[[i, j]].T), color="grey", lw=0.8)
        return
    ax.plot_wireframe(100 * x, 100 * y, 100 * z, color="grey", lw=0.4, alpha=0.5)


def pose_figure(obj: ObjectSpec, grasp_types: Sequence[str], position: torch.Tensor, rotation: torch.Tensor,
                path: str | Path, max_per_type: int = 60, axis_fraction: float = 0.15, title: str = "") -> Path:
    """Hand frames of the given grasps (object poses in the hand frame) drawn around ``obj``; PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    types = list(dict.fromkeys(grasp_types))
    fig = plt.figure(figsize=(3.2 * len(types), 3.6))
    origin, axes = hand_frames_in_object(position, rotation)
    kinds = np.asarray(grasp_types)
    extent = max(float(np.abs(origin).max()), 0.02)
    axis_length = axis_fraction * extent  # frames readable at the scale of the hand-object distance
    for k, t in enumerate(types):
        ax = fig.add_subplot(1, len(types), k + 1, projection="3d")
        _object_outline(ax, obj)
        for i in np.flatnonzero(kinds == t)[:max_per_type]:
            for a in range(3):
                seg = 100 * np.stack([origin[i], origin[i] + axis_length * axes[i, a]])
                ax.plot(*seg.T, color=_AXIS_COLOURS[a], lw=0.8)
        lim = 100 * (extent + axis_length)
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), title=t.replace("_", " "))
        ax.set_box_aspect((1, 1, 1))
        ax.tick_params(labelsize=6)
    fig.suptitle(title or f"6-DoF hand poses around {obj.name} (cm; x red, y green, z blue)")
    fig.tight_layout()
    out = atomic_write(Path(path), lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return out


def object_pose_figure(td, manifest: dict, objects, name: str, path: str | Path, title: str = "") -> Path | None:
    """:func:`pose_figure` for the rows of ``td`` on object ``name`` (``object_type`` one-hot over the
    manifest's ``objects``, ``grasp_type`` over its ``grasp_types``). With no such rows the figure says so."""
    from tensorsyn.data import schema
    from tensorsyn.sampling.keys import OBJECT_TYPE

    object_names = manifest["objects"]
    rows = td[td[OBJECT_TYPE].argmax(-1) == list(object_names).index(name)] if name in object_names else td[:0]
    if not len(rows):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, f"no grasps on {name} to show" + ("" if name in object_names else
                f" ({name} is not among the generated objects)"), ha="center", va="center")
        fig.suptitle(title or f"6-DoF hand poses around {name}")
        out = atomic_write(Path(path), lambda f: fig.savefig(f, format="png", dpi=110))
        plt.close(fig)
        return out
    kinds = schema.decode(rows[schema.GRASP_TYPE], manifest["grasp_types"])
    return pose_figure(objects[name], kinds, rows[schema.POSITION], rows[schema.ROTATION], path, title=title)
