"""Offscreen pictures of hand postures (decoded-grid figures), through the grasp scene's camera.

Uses whatever ``MUJOCO_GL`` selects (``osmesa`` on CPU machines). The renderer is closed
explicitly: OSMesa raises at interpreter exit otherwise.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tensorsyn.sim.scene import build_grasp_scene
from tensorsyn.hands import HandSpec
from tensorsyn.physics import PhysicsOptions


def render_postures(hand: HandSpec, postures: np.ndarray, size: int = 160) -> np.ndarray:
    """[B, size, size, 3] uint8 images of the hand (no object) at each posture [B, n_joints]."""
    scene = build_grasp_scene(hand, None, PhysicsOptions())
    model = scene.model
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, size)
    model.vis.global_.offheight = max(model.vis.global_.offheight, size)
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.distance, camera.azimuth, camera.elevation = 0.3, 120.0, -25.0
    renderer = mujoco.Renderer(model, size, size)
    try:
        images = []
        for q in np.asarray(postures, dtype=float):
            scene.set_state(data, q)
            mujoco.mj_forward(model, data)
            camera.lookat[:] = data.site_xpos[scene.fingertip_site_ids].mean(0)  # frame every posture alike
            renderer.update_scene(data, camera=camera)
            images.append(renderer.render().copy())
        return np.stack(images)
    finally:
        renderer.close()
