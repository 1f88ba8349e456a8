"""The regrasp protocol, shared by the batched experiment and the composer task (thesis 3.2.3).

One execution: perturb the world (friction, start pose of the object), settle the start grasp
(actuators press with gravity off, then gravity on: a start grasp that does not hold is excluded),
ramp the position targets through the trajectory's waypoints, hold the goal, then test that the
object is still held. Everything random comes from a recorded integer seed, so any execution can
be repeated on its own (``run_seed``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from tensorsyn.data.verify import virtual_fingers_touch
from tensorsyn.rotations import axis_angle_quat, quat_difference, quat_mul


@dataclass
class RegraspConfig:
    """Timing, success thresholds and perturbation sizes of one regrasp execution (SI, radians)."""

    steps_per_waypoint: int = 50   # control steps per waypoint: 0.1 s at dt 0.002
    close_time: float = 0.3        # s, settle phase 1: gravity off, the actuators press the start grasp
    settle_time: float = 0.5       # s, settle phase 2: gravity on; the start grasp must hold on its own
    hold_time: float = 1.0         # s at the goal posture
    max_drift: float = 0.03        # m, object motion relative to the palm (settled pose -> end)
    max_rotation: float = 0.785    # rad
    friction: float = 0.1          # relative: every geom's friction scaled by U(1 - f, 1 + f)
    position_noise: float = 0.001  # m, uniform per axis, on the object's start position
    rotation_noise: float = 0.02   # rad, uniform per axis (rotation vector) on its start orientation
    actuator_noise: float = 0.01   # rad, Gaussian offset of every actuator target per waypoint

    def __post_init__(self) -> None:
        if self.steps_per_waypoint < 1:
            raise ValueError(f"regrasp.protocol.steps_per_waypoint={self.steps_per_waypoint}: must be >= 1")
        for name in ("close_time", "settle_time", "hold_time", "max_drift", "max_rotation", "friction",
                     "position_noise", "rotation_noise", "actuator_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"regrasp.protocol.{name}={getattr(self, name)}: must be >= 0")
        if self.friction >= 1:
            raise ValueError(f"regrasp.protocol.friction={self.friction}: must be below 1")

    def steps(self, seconds: float, timestep: float) -> int:
        return int(round(seconds / timestep))


def run_seed(seed: int, *key: int) -> int:
    """A 63-bit seed for one execution, derived from the experiment seed and its indices."""
    state = np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key)).generate_state(2, np.uint32)
    return int((int(state[0]) << 31) ^ int(state[1]))


@dataclass(frozen=True)
class StartPerturbation:
    """Friction scale and object start-pose offset (hand frame) of one run."""

    seed: int
    friction_scale: float
    position: np.ndarray  # [3] m
    rotation: np.ndarray  # [3] rad, rotation vector applied before the dataset orientation

    @classmethod
    def sample(cls, seed: int, cfg: RegraspConfig) -> "StartPerturbation":
        rng = np.random.default_rng(seed)
        return cls(seed, float(rng.uniform(1 - cfg.friction, 1 + cfg.friction)),
                   rng.uniform(-cfg.position_noise, cfg.position_noise, 3),
                   rng.uniform(-cfg.rotation_noise, cfg.rotation_noise, 3))

    def object_pose(self, pos, quat) -> tuple[np.ndarray, np.ndarray]:
        """The perturbed start pose (hand frame, quaternion w, x, y, z)."""
        angle = float(np.linalg.norm(self.rotation))
        dq = axis_angle_quat(self.rotation / angle if angle > 0 else np.array([1.0, 0, 0]), angle)
        return np.asarray(pos, dtype=float) + self.position, quat_mul(dq, quat)


def actuator_noise(seed: int, cfg: RegraspConfig, n_waypoints: int, nu: int) -> np.ndarray:
    """[n_waypoints, nu] Gaussian target offsets (rad) of one execution."""
    return np.random.default_rng(seed).normal(0.0, cfg.actuator_noise, (n_waypoints, nu))


def scale_friction(model: mujoco.MjModel, base_friction: np.ndarray, scale: float) -> None:
    """Every geom's friction = ``scale`` x its base value (MuJoCo takes the max of the two geoms'
    friction per contact, so scaling only the object's would leave hand-object contacts unchanged)."""
    model.geom_friction[:] = base_friction * scale


def targets(scene, postures: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
    """ctrl [..., nu] for ``postures`` [..., n_joints], plus ``noise`` on the hand's actuators, clipped."""
    ctrl = scene.posture_to_ctrl(postures)
    if noise is not None:
        ids = scene.actuator_ids
        ctrl[..., ids] = np.clip(ctrl[..., ids] + noise[..., ids], scene.ctrl_range[:, 0], scene.ctrl_range[:, 1])
    return ctrl


def ramp(previous: np.ndarray, target: np.ndarray, n: int) -> np.ndarray:
    """[..., n, nu] targets moving linearly from ``previous`` (excluded) to ``target`` (included)."""
    w = (np.arange(1, n + 1) / n)[:, None]
    return previous[..., None, :] + w * (target - previous)[..., None, :]


def control_schedule(start_ctrl: np.ndarray, waypoint_ctrl: np.ndarray, steps_per_waypoint: int,
                     hold_steps: int) -> np.ndarray:
    """[..., W * steps_per_waypoint + hold_steps, nu]: from the start posture's targets through the W
    waypoints' targets [..., W, nu], one linear ramp per waypoint, then the last one held."""
    points = np.concatenate([start_ctrl[..., None, :], waypoint_ctrl], axis=-2)
    segments = ramp(points[..., :-1, :], points[..., 1:, :], steps_per_waypoint)  # [..., W, n, nu]
    segments = segments.reshape(*segments.shape[:-3], -1, segments.shape[-1])
    hold = np.repeat(waypoint_ctrl[..., -1:, :], hold_steps, axis=-2)
    return np.concatenate([segments, hold], axis=-2)


@dataclass
class HoldOutcome:
    """The held test at the end of an execution (or of the settle phase)."""

    success: bool
    contacts_ok: bool   # the object is pinched in some precision grasp (see ``pinched``)
    drift: float        # m, relative to the palm
    rotation: float     # rad


def pinched(scene, data: mujoco.MjData, grasp_types=None) -> bool:
    """The object is held between fingertip segments: both virtual fingers of at least one of
    ``grasp_types`` (default: all of the hand's) touch it, the dataset verification's test
    (``virtual_fingers_touch``). A regrasp may end in a pinch other than the goal's type; an object
    lying on the palm or the fingers' backs touches no such pair."""
    return any(virtual_fingers_touch(scene, data, t) for t in (grasp_types or scene.hand.grasp_type_names))


def hold_outcome(scene, data: mujoco.MjData, ref_pos, ref_quat, cfg: RegraspConfig, grasp_types=None) -> HoldOutcome:
    """Whether ``data`` (collision computed) still holds the object (``pinched``) within the
    drift limits from the reference pose (hand frame)."""
    pos, quat = scene.object_pose_in_hand(data)
    dq = quat_difference(quat, ref_quat)
    drift, rotation = float(np.linalg.norm(pos - ref_pos)), float(np.linalg.norm(dq))
    contacts = pinched(scene, data, grasp_types)
    return HoldOutcome(contacts and drift < cfg.max_drift and rotation < cfg.max_rotation, contacts, drift, rotation)
