"""Fingertip 3-D force sensors, as an FTS-3 on each fingertip reports them (thesis 4.3.1).

A reading is the sum of MuJoCo contact forces (``mj_contactForce``) acting on the geoms of a
fingertip's distal segment, rotated into that fingertip's sensor frame: z is the inward pad
normal (a pressing force has f_z > 0), x points along the finger (the distal body's z axis,
made orthogonal to z), y = z cross x. The frame comes from the fingertip's pad contact point
(the hand config's ``pads``). The sensor is sampled by the task at the control rate (50 Hz) while the physics
runs faster; Gaussian noise of ``noise_std`` newtons per axis is added to each sample.
World-frame forces use the fingertip poses from MuJoCo's forward kinematics (``xmat``).
Contacts between two bodies of the hand (the Shadow model's neighbouring fingertips touch in
many postures) are not counted: a pad sensor measures what the hand touches, not the next finger.
"""

from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np

from tensorsyn.hands import HandSpec


def _sensor_frame(normal: Sequence[float]) -> np.ndarray:
    """Columns x, y, z of the sensor frame in the distal body frame, z = -(outward pad normal)."""
    z = -np.asarray(normal, dtype=float)
    z /= np.linalg.norm(z)
    x = np.array([0.0, 0.0, 1.0]) - z[2] * z  # along the finger
    if np.linalg.norm(x) < 1e-6:
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


FRAMES = ("pad", "contact")


class FingertipForceSensors:
    """Reads [n_tips, 3] fingertip-frame forces and [n_tips, 3, 3] frame-to-world rotations.

    ``tips`` name fingertips of ``hand.fingertips`` (None: all of them); ``body_prefix`` is the scope composer puts
    before the hand's names in the compiled model (``"shadow/"``).

    ``frame="pad"`` is the FTS-3's fixed frame (z = inward pad normal). ``frame="contact"`` turns z
    onto the force-weighted contact normal of the touching geoms (x stays along the finger), as a
    tactile skin that knows where it is pressed would: the Shadow fingertips are capsules, so an
    object touched off the pad centre reads as a large tangential force in the pad frame.
    """

    def __init__(self, model: mujoco.MjModel, hand: HandSpec, tips: Sequence[str] | None = None, *, body_prefix: str = "",
                 noise_std: float = 0.002, frame: str = "contact"):
        self.tips = list(hand.fingertips) if tips is None else list(tips)
        if not self.tips:
            raise ValueError("fingertip sensors: no fingertips given")
        bodies, frames = [], []
        for tip in self.tips:
            if tip not in hand.fingertips:
                raise ValueError(f"fingertip {tip!r} is not in hand {hand.name!r} fingertips {list(hand.fingertips)}")
            pad = hand.contact_points[hand.pads[tip]]
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_prefix + pad.body)
            if body < 0:
                raise ValueError(f"fingertip {tip!r}: body {body_prefix + pad.body!r} is not in the compiled model")
            bodies.append(body)
            frames.append(_sensor_frame(pad.normal))
        if noise_std < 0:
            raise ValueError(f"sensor noise_std={noise_std} must be non-negative")
        if frame not in FRAMES:
            raise ValueError(f"sensor frame={frame!r}: expected one of {FRAMES}")
        self.frame = frame
        self.model, self.noise_std = model, float(noise_std)
        self.body_ids = np.array(bodies, dtype=int)
        self.frames = np.stack(frames)                     # [n_tips, 3, 3] sensor -> body
        self._tip_of_body = {b: i for i, b in enumerate(bodies)}
        root = model.body_rootid[bodies[0]]
        self._hand_body = model.body_rootid == root  # bodies of the hand's kinematic tree
        self._wrench = np.zeros(6)

    @property
    def n_tips(self) -> int:
        return len(self.tips)

    def _contacts(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World net force on each distal segment and its force-weighted inward contact normal."""
        force, normal = np.zeros((self.n_tips, 3)), np.zeros((self.n_tips, 3))
        body_of = self.model.geom_bodyid
        for i in range(data.ncon):
            c = data.contact[i]
            b1, b2 = int(body_of[c.geom1]), int(body_of[c.geom2])
            if self._hand_body[b1] and self._hand_body[b2]:
                continue
            for side, body in ((1.0, b2), (-1.0, b1)):  # the force acts on geom2 along +normal
                tip = self._tip_of_body.get(body)
                if tip is not None:
                    mujoco.mj_contactForce(self.model, data, i, self._wrench)
                    frame = c.frame.reshape(3, 3)
                    force[tip] += side * (frame.T @ self._wrench[:3])
                    normal[tip] += side * self._wrench[0] * frame[0]
        return force, normal

    def _rotations(self, data: mujoco.MjData, normal: np.ndarray) -> np.ndarray:
        pad = data.xmat[self.body_ids].reshape(-1, 3, 3) @ self.frames
        if self.frame == "pad":
            return pad
        out = pad.copy()
        for t in np.flatnonzero(np.linalg.norm(normal, axis=-1) > 1e-9):
            z = normal[t] / np.linalg.norm(normal[t])
            x = pad[t, :, 0] - (pad[t, :, 0] @ z) * z
            if np.linalg.norm(x) < 1e-6:
                x = pad[t, :, 1] - (pad[t, :, 1] @ z) * z
            x /= np.linalg.norm(x)
            out[t] = np.stack([x, np.cross(z, x), z], axis=1)
        return out

    def world_rotations(self, data: mujoco.MjData) -> np.ndarray:
        """[n_tips, 3, 3] sensor frame -> world, from the distal bodies' poses (and contacts)."""
        return self._rotations(data, self._contacts(data)[1])

    def world_forces(self, data: mujoco.MjData) -> np.ndarray:
        """[n_tips, 3] net contact force on each distal segment in the world frame (noise-free)."""
        return self._contacts(data)[0]

    def exact(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(noise-free forces in each sensor frame [n_tips, 3], sensor-to-world rotations [n_tips, 3, 3])."""
        force, normal = self._contacts(data)
        rot = self._rotations(data, normal)
        return np.einsum("tji,tj->ti", rot, force), rot

    def read(self, data: mujoco.MjData, rng: np.random.RandomState | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(forces in each sensor frame [n_tips, 3] with noise, sensor-to-world rotations [n_tips, 3, 3])."""
        local, rot = self.exact(data)
        if self.noise_std > 0:
            if rng is None:
                raise ValueError("sensor noise is on: pass a random state")
            local = local + rng.normal(0.0, self.noise_std, local.shape)
        return local, rot
