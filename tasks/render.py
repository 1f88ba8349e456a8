"""Offscreen pictures of hand postures (decoded-grid figures), through the grasp scene's camera.

Every posture is seen by the same camera, framed on the whole hand (the palm and digit bodies over
all the postures drawn), on a neutral grey background (the arena's sky and floor are masked out
with MuJoCo's segmentation render). ``import tensorsyn`` has chosen the offscreen GL backend
before MuJoCo loads. The renderer is closed explicitly: OSMesa raises at interpreter exit otherwise.
"""

from __future__ import annotations

import math

import tensorsyn  # noqa: F401  first: the headless GL backend choice

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from tensorsyn.hands import HandSpec  # noqa: E402
from tensorsyn.physics import PhysicsOptions  # noqa: E402
from tensorsyn.sim.scene import build_grasp_scene  # noqa: E402

BACKGROUND = (170, 174, 180)  # uint8 RGB behind the hand: neutral grey, the white hand stands out


def _hand_bodies(model: mujoco.MjModel, hand: HandSpec) -> list[int]:
    """Body ids of the palm, its parent (the wrist) and the digits; the forearm is left out of the framing."""
    names = [hand.palm_body, *(b for bodies in dict(hand.digits).values() for b in bodies)]
    all_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) or "" for i in range(model.nbody)]
    ids = [i for i, full in enumerate(all_names) if any(full == n or full.endswith("/" + n) for n in names)]
    palm = next(i for i, full in enumerate(all_names) if full == hand.palm_body or full.endswith("/" + hand.palm_body))
    return [int(model.body_parentid[palm]), *ids]


def render_postures(hand: HandSpec, postures: np.ndarray, size: int = 200) -> np.ndarray:
    """[B, size, size, 3] uint8 images of the hand (no object) at each posture [B, n_joints]."""
    scene = build_grasp_scene(hand, None, PhysicsOptions())
    model = scene.model
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, size)
    model.vis.global_.offheight = max(model.vis.global_.offheight, size)
    data = mujoco.MjData(model)
    bodies, postures = _hand_bodies(model, hand), np.asarray(postures, dtype=float)
    points = []
    for q in postures:
        scene.set_state(data, q)
        mujoco.mj_forward(model, data)
        points.append(data.xpos[bodies].copy())
    points = np.concatenate(points)
    low, high = points.min(0), points.max(0)
    camera = mujoco.MjvCamera()
    camera.azimuth, camera.elevation = 120.0, -25.0
    camera.lookat[:] = (low + high) / 2
    radius = np.linalg.norm(high - low) / 2 + 0.02  # + the finger geoms around the body origins
    camera.distance = radius / math.sin(math.radians(model.vis.global_.fovy) / 2)
    on_hand = np.append(model.geom_bodyid != 0, False)  # by geom id; index -1 (no geom) -> False
    renderer = mujoco.Renderer(model, size, size)
    try:
        images = []
        for q in postures:
            scene.set_state(data, q)
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            rgb = renderer.render().copy()
            renderer.enable_segmentation_rendering()
            seg = renderer.render()[..., 0]
            renderer.disable_segmentation_rendering()
            rgb[~on_hand[seg]] = BACKGROUND  # sky, floor and other world geoms
            images.append(rgb)
        return np.stack(images)
    finally:
        renderer.close()
