"""Collision primitives fitted to mesh vertices, and the hand mount frame: shared by the URDF
conversion (:mod:`tensorsyn.hands.urdf`) and the MJCF loader (:mod:`tensorsyn.hands.mjcf`).

A capsule lies along the principal axis of the vertices; a box takes given axes (the mount frame, for
palm-like parts whose principal axes are oblique). Both bound a central quantile of the vertices, so
a few protruding vertices do not inflate them; :func:`coverage` says how well a fit covers its mesh.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

# Fit parameters (the cache keys of both users include them).
CAPSULE_RADIUS_QUANTILE = 0.8  # of the vertices' distances from the principal axis
BOX_QUANTILES = (0.02, 0.98)  # of the vertices' coordinates along each box axis


def cache_dir() -> Path:
    """Where converted hands and fitted collision geoms are cached (built once per machine)."""
    return Path(os.environ.get("TENSORSYN_CACHE", Path.home() / ".cache" / "tensorsyn")) / "hands"


def geom_vertices(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """A mesh geom's vertices in its body's frame (MuJoCo recentres meshes: the geom frame holds the offset)."""
    m = model.geom_dataid[geom]
    v = model.mesh_vert[model.mesh_vertadr[m]: model.mesh_vertadr[m] + model.mesh_vertnum[m]]
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[geom])
    return v @ rot.reshape(3, 3).T + model.geom_pos[geom]


def principal_frame(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre of the vertices' extent and a right-handed frame (columns) with the longest axis as z."""
    mean = v.mean(0)
    _, _, vt = np.linalg.svd(v - mean, full_matrices=False)
    axes = vt[[2, 1, 0]].T  # smallest, middle, largest variance -> x, y, z
    if np.linalg.det(axes) < 0:
        axes[:, 0] *= -1
    local = (v - mean) @ axes
    centre = mean + axes @ ((local.max(0) + local.min(0)) / 2)
    return centre, axes


def fit_primitive(v: np.ndarray, box_axes: np.ndarray | None) -> dict:
    """A capsule, or a box with the given axes (columns), fitted to vertices: type, size, pos,
    rotation matrix (all in the vertices' frame)."""
    if box_axes is not None:
        local = v @ box_axes
        lo, hi = np.quantile(local, BOX_QUANTILES[0], axis=0), np.quantile(local, BOX_QUANTILES[1], axis=0)
        return {"type": "box", "size": (hi - lo) / 2, "pos": box_axes @ ((hi + lo) / 2), "rot": box_axes}
    centre, axes = principal_frame(v)
    local = (v - centre) @ axes
    radius = float(np.quantile(np.linalg.norm(local[:, :2], axis=1), CAPSULE_RADIUS_QUANTILE))
    half = max(float(local[:, 2].max() - local[:, 2].min()) / 2 - radius, 1e-4)
    return {"type": "capsule", "size": np.array([radius, half]), "pos": centre, "rot": axes}


def coverage(v: np.ndarray, fit: dict, margin: float) -> tuple[float, float]:
    """(fraction of the vertices inside the fit inflated by ``margin`` m, the fit's volume over the
    volume of the vertices' bounding box in the fit's frame)."""
    local = (v - fit["pos"]) @ fit["rot"]
    size = np.asarray(fit["size"], dtype=float)
    extent = np.prod(np.maximum(local.max(0) - local.min(0), 1e-6))
    if fit["type"] == "box":
        inside = (np.abs(local) <= size + margin).all(1)
        volume = np.prod(2 * size)
    else:
        r, h = size
        nearest = np.outer(np.clip(local[:, 2], -h, h), [0.0, 0.0, 1.0])  # the closest point of the axis segment
        inside = np.linalg.norm(local - nearest, axis=1) <= r + margin
        volume = np.pi * r * r * 2 * h + 4 / 3 * np.pi * r ** 3
    return float(inside.mean()), float(volume / extent)


def mount_rotation(fingers: np.ndarray, palm: np.ndarray) -> np.ndarray:
    """Rotation (rows: mount axes in the given frame's coordinates) taking ``fingers`` to +z and the
    outward palm normal ``palm`` (made orthogonal to the fingers) to -y: the Shadow mount frame."""
    z = fingers / np.linalg.norm(fingers)
    normal = palm - (palm @ z) * z
    y = -normal / np.linalg.norm(normal)
    return np.stack([np.cross(y, z), y, z])


def mat_quat(rot: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(rot, dtype=float).reshape(-1))
    return q
