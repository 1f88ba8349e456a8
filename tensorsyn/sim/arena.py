"""A bare arena for grasping: lights, look-at cameras, optionally a floor."""

from __future__ import annotations

import numpy as np
from dm_control import composer


def look_at_xyaxes(pos, target, up=(0.0, 0.0, 1.0)) -> list[float]:
    """MJCF ``xyaxes`` of a camera at ``pos`` looking at ``target`` (MuJoCo cameras look along -z)."""
    forward = np.asarray(target, dtype=float) - np.asarray(pos, dtype=float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down: any horizontal right axis
        right = np.cross(forward, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    return [*right, *np.cross(right, forward)]


class GraspArena(composer.Arena):
    """Two lights and, if ``floor_z`` is given, a checkered floor plane at that height.

    Grasp checks leave the floor out so a dropped object falls freely and is easy to detect.
    """

    def _build(self, name: str = "grasp_arena", floor_z: float | None = None):
        super()._build(name=name)
        root = self._mjcf_root
        root.worldbody.add("light", name="key", directional="true", pos=[0, 0, 2], dir=[0, 0.3, -1],
                           diffuse=[0.7, 0.7, 0.7], specular=[0.2, 0.2, 0.2], castshadow="false")
        root.worldbody.add("light", name="fill", directional="true", pos=[0, 0, 2], dir=[0, -0.5, 1],
                           diffuse=[0.3, 0.3, 0.3], specular=[0, 0, 0], castshadow="false")
        self._floor = None
        if floor_z is not None:
            tex = root.asset.add("texture", name="grid", type="2d", builtin="checker", width=256, height=256,
                                 rgb1=[0.25, 0.3, 0.35], rgb2=[0.2, 0.22, 0.25])
            mat = root.asset.add("material", name="grid", texture=tex, texrepeat=[8, 8], reflectance=0.1)
            self._floor = root.worldbody.add("geom", name="floor", type="plane", size=[1, 1, 0.05],
                                             pos=[0, 0, floor_z], material=mat)

    def add_camera(self, name: str, pos, target, fovy: float = 45.0):
        """A fixed camera at ``pos`` (world) looking at ``target``."""
        return self._mjcf_root.worldbody.add("camera", name=name, pos=list(pos), fovy=fovy,
                                             xyaxes=look_at_xyaxes(pos, target))

    @property
    def floor(self):
        return self._floor
