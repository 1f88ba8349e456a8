"""Figure 5.6: 6-DoF hand poses around an object, one panel per grasp type, each pose a frame."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from tensorsyn.objects import ObjectSpec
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


def _bounding_radius(obj: ObjectSpec) -> float:
    """Radius (m) of the sphere about the object's centre that holds it."""
    if obj.shape == "sphere":
        return obj.size[0]
    return float(np.hypot(*obj.size)) if obj.shape == "cylinder" else float(np.linalg.norm(obj.size))


def _pose_legend(fig, held: np.ndarray | None) -> None:
    """What a triad's colours and its base marker mean, below the panels."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, label=f"hand {a} axis") for a, c in zip("xyz", _AXIS_COLOURS)]
    handles.append(Line2D([], [], color="grey", lw=0.8, label="object"))
    if held is not None:
        handles += [Line2D([], [], ls="", marker="o", color="k", ms=4, label="held"),
                    Line2D([], [], ls="", marker="x", color="k", ms=5, label="failed (did not hold)")]
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=len(handles), fontsize=8)


def pose_figure(obj: ObjectSpec, grasp_types: Sequence[str], position: torch.Tensor, rotation: torch.Tensor,
                path: str | Path, max_per_type: int = 60, title: str = "", type_order: Sequence[str] | None = None,
                held: torch.Tensor | None = None) -> Path:
    """Hand frames of the given grasps (object poses in the hand frame) around ``obj``, a panel per grasp
    type in ``type_order`` (default: sorted), each frame's base marked held or failed where ``held`` is given; PNG.

    The hand frame's origin (the mount) sits far from the object (tens of centimetres), so each
    frame is drawn in the mount's direction on a shell just outside the object: the axes stay at the object's
    scale, and the title gives the mount distance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tensorsyn.plotting import save_figure

    present = set(grasp_types)
    types = [t for t in (type_order if type_order is not None else sorted(present)) if t in present]
    fig = plt.figure(figsize=(3.4 * len(types), 3.8))
    origin, axes = hand_frames_in_object(position, rotation)
    distance = np.linalg.norm(origin, axis=1)
    radius = _bounding_radius(obj)
    shell, axis_length = 1.5 * radius, 0.35 * radius  # frames just outside the object, readable at its scale
    base = shell * origin / np.maximum(distance, 1e-9)[:, None]
    kinds, ok = np.asarray(grasp_types), None if held is None else np.asarray(held, dtype=bool)
    lim = 100 * (shell + axis_length)
    for k, t in enumerate(types):
        ax = fig.add_subplot(1, len(types), k + 1, projection="3d")
        _object_outline(ax, obj)
        rows = np.flatnonzero(kinds == t)[:max_per_type]
        for i in rows:
            for a in range(3):
                seg = 100 * np.stack([base[i], base[i] + axis_length * axes[i, a]])
                ax.plot(*seg.T, color=_AXIS_COLOURS[a], lw=0.8)
        if ok is not None:
            for mask, marker in ((ok[rows], "o"), (~ok[rows], "x")):
                if mask.any():
                    ax.scatter(*(100 * base[rows[mask]]).T, color="k", marker=marker, s=10 if marker == "o" else 14)
        shown = f"{len(rows)} of {int((kinds == t).sum())}" if len(rows) < (kinds == t).sum() else f"{len(rows)}"
        held_note = f", {int(ok[kinds == t].sum())} held" if ok is not None else ""
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), title=f"{t.replace('_', ' ')} ({shown}{held_note})",
               xlabel="x (cm)", ylabel="y (cm)", zlabel="z (cm)")
        ax.title.set_fontsize(9)
        ax.set_box_aspect((1, 1, 1))
        ax.tick_params(labelsize=6)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.label.set_fontsize(7)
    _pose_legend(fig, ok)
    fig.suptitle(f"{title or f'6-DoF hand poses around {obj.name}'} (object frame)\n"
                 f"each hand frame drawn at {100 * shell:.1f} cm in its mount's direction "
                 f"(the mount is {100 * float(np.median(distance)):.0f} cm from the object centre, median)", fontsize=9)
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.16, top=0.82, wspace=0.25)  # 3-D labels and the legend below
    return save_figure(fig, path, dpi=110)


def object_pose_figure(td, manifest: dict, objects, name: str, path: str | Path, title: str = "") -> Path | None:
    """:func:`pose_figure` for the rows of ``td`` on object ``name`` (``object_type`` one-hot over the
    manifest's ``objects``, ``grasp_type`` over its ``grasp_types``). With no such rows the figure says so."""
    from tensorsyn.data import schema
    from tensorsyn.plotting import save_figure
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
        return save_figure(fig, path, dpi=110)
    kinds = schema.decode(rows[schema.GRASP_TYPE], manifest["grasp_types"])
    return pose_figure(objects[name], kinds, rows[schema.POSITION], rows[schema.ROTATION], path, title=title,
                       type_order=manifest["grasp_types"], held=rows.get(schema.VERIFIED, None))
