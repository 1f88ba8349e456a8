"""Task-oriented grasping (thesis 6.1.2): lift a tool, grasping it where the post-grasp intent says.

A robot (Jaco arm + hand, or the hand on a floating base: :mod:`tasks.arm`) stands before a table
with one tool (:mod:`tasks.tools`) whose position and yaw get Gaussian noise each episode; the
intent (use / handoff) is drawn each episode. Action = [end-effector displacement, hand action
(:mod:`tensorsyn.rl.action_space`)], all in [-1, 1]. The displacement is the thesis' 6-DoF one
(6.1.2, "a 6-DoF pose for the end-effector"): 3 translations of up to ``ee_scale`` m and a rotation
vector of up to ``rot_scale`` rad per axis per step, world frame, about the palm; ``rotation=False``
keeps the palm's orientation (3 translations only). The arm owns the palm's orientation for every
hand action head (the heads hold the hand's wrist joints, its ``fixed_joints``).

Reward r = w1 (r_tips + r_palm) + w2 p (r_height + r_lifted) + w3 r_rot: r_tips / r_palm are
``1 - tanh(d / dist_scale)`` of the mean thumb/index/middle fingertip distance (the fingertips the
hand YAML's ``roles`` names) and of the palm's distance to the intent's grasp target (the palm
body's centre of mass: a palm body's origin sits at the wrist, about 10 cm from where a power grasp
holds the handle, so rewarding the origin at the target pulled the fingers past it); r_height is
the object's rise as a fraction of ``lift_height`` (capped at 1), r_lifted ``lift_bonus`` once
above it, both only while the tool is grasped. With ``lift_at_target`` the lift terms are scaled by
p = ``1 - tanh(d_grasp / dist_scale)`` of the grasp point's distance to the intent's target (p = 1
without): unscaled, the lift terms (up to 4 per step) outweigh the target terms (up to 2) and a
policy lifts the hammer by its head whatever the intent. Grasped: touched by the thumb (the digit of ``roles.thumb``) and at least one other digit
(``digits`` of the hand YAML; a first version counted any hand contact, and PPO learned to scoop
the hammer up with the forearm); r_rot the cosine between the palm normal (``palm_normal``) and
world down. Success (Table 6.1) = lifted above ``lift_height`` while grasped; ``oriented`` = the
grasp point (mean of the three fingertips, object frame) is nearer this intent's target than the
other's, the task orientation of a successful grasp (Figures 6.7, 6.9).
"""

from __future__ import annotations

from functools import partial
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np
import torch
from dm_control import composer
from dm_control.composer.observation import observable
from dm_env import specs

from tensorsyn.sim.arena import GraspArena
from tasks.arm import palm_in_mount
from tasks.tools import ToolProp
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import quat_mul, quat_to_matrix
from tensorsyn.rl.action_space import HandActionHead
from tensorsyn.tools import CATEGORIES, INTENTS, tool
from torchrl.envs import SerialEnv

GRASP_ROLES = ("thumb", "index", "middle")  # the fingertips whose distance to the target is rewarded (HandSpec.roles)


_DIVERGENCE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


# The MjData fields TogTask.measure reads (each world's, stacked)
FRAME_FIELDS = ("xpos", "xquat", "xmat", "xipos", "site_xpos", "qpos")


def _divergence_warnings(data) -> int:
    """How many times MuJoCo flagged a diverging state (bad qpos, qvel or qacc)."""
    return sum(int(data.warning[w].number) for w in _DIVERGENCE)


def diverged(data, warnings_before: int) -> float:
    """1.0 if ``data`` diverged since MuJoCo's divergence count was ``warnings_before``, or its
    accelerations are not finite (the ``diverged`` observable)."""
    return float(_divergence_warnings(data) > warnings_before or not np.isfinite(data.qacc).all())


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


class TogTask(composer.Task):
    """One tool per episode (drawn from ``tools``), one intent per episode (drawn uniformly).

    ``robot`` is a robot factory (``conf/robot/*.yaml``), called with the arena and the hand.
    """

    def __init__(self, hand, physics: PhysicsOptions, hand_action: HandActionHead,
                 targets: Mapping[str, torch.Tensor], *, robot: Callable, tools: Sequence[str] = CATEGORIES,
                 n_substeps: int = 8, table_height: float = 0.3, table_size=(0.35, 0.45, 0.02),
                 table_pos=(0.55, 0.0), tool_pos=(0.55, 0.0), position_noise: float = 0.02, yaw_noise: float = 0.2,
                 start_height: float = 0.12, start_noise: float = 0.02, hand_yaw: float = -1.5708,
                 ee_scale: float = 0.015, rotation: bool = True, rot_scale: float = 0.05,
                 observe_category: bool = True, weights=(1.0, 2.0, 0.2), dist_scale: float = 0.1,
                 lift_height: float = 0.05, lift_bonus: float = 1.0, lift_at_target: bool = True, fall_margin: float = 0.05,
                 workspace_height: float = 0.3,
                 condim: int = 4, intent: str | None = None):
        self._hand_spec, self._head = hand, hand_action
        self._grasp_tips = hand.role_tips(*GRASP_ROLES)  # a hand without these roles fails here, before physics
        self._tools = [tool(t) for t in tools]
        missing = [t.name for t in self._tools if t.name not in targets]
        if missing:
            raise ValueError(f"no grasp targets for tools {missing} (targets have {sorted(targets)})")
        if intent is not None and intent not in INTENTS:
            raise ValueError(f"intent={intent!r}: expected one of {INTENTS} or null (drawn per episode)")
        self._targets = {k: np.asarray(v, dtype=float) for k, v in targets.items()}
        self._fixed_intent = intent
        self._arena = GraspArena(floor_z=0.0)
        self._table_top = table_height
        self._arena.mjcf_model.worldbody.add(
            "geom", name="table", type="box", size=list(table_size), rgba=[0.6, 0.55, 0.45, 1],
            pos=[table_pos[0], table_pos[1], table_height - table_size[2]], friction=[1.0, 0.005, 0.0001])
        self._arena.add_camera("front", (table_pos[0] + 0.8, 0.0, table_height + 0.5), (table_pos[0], 0.0, table_height))
        self._robot = robot(self._arena, hand)
        # One prop per tool, all in the model; the ones not in play wait under the floor.
        self._props = [ToolProp(t, condim=condim) for t in self._tools]
        self._prop_frames = [self._arena.add_free_entity(p) for p in self._props]
        physics.apply_to_mjcf(self._arena.mjcf_model)
        self.set_timesteps(control_timestep=n_substeps * physics.timestep, physics_timestep=physics.timestep)
        self._tool_pos = np.asarray(tool_pos, dtype=float)
        self._noise = (position_noise, yaw_noise, start_noise)
        self._start_height, self._hand_yaw = start_height, hand_yaw
        self._ee_scale, self._rotation, self._rot_scale = ee_scale, rotation, rot_scale
        self._observe_category = observe_category
        self._w = np.asarray(weights, dtype=float)
        self._dist_scale, self._lift_height, self._lift_bonus = dist_scale, lift_height, lift_bonus
        self._lift_at_target = lift_at_target
        # The palm may be commanded only over the table, up to workspace_height above it: random
        # exploration otherwise swings the Jaco's palm away from the table and into its own links.
        half = np.asarray(table_size[:2], dtype=float)
        self._workspace = (np.array([*(np.asarray(table_pos) - half), table_height]),
                           np.array([*(np.asarray(table_pos) + half), table_height + workspace_height]))
        self._fall_margin = fall_margin
        self._n_arm = 6 if rotation else 3
        self._palm_quat = palm_in_mount(hand)[1]
        self._bound = None
        self._active, self._intent, self._z0, self._warnings = 0, 0, 0.0, 0
        self._metrics: dict[str, np.ndarray | float] = {}
        self._build_observables()

    # ---- composer plumbing ---------------------------------------------------------------------
    @property
    def root_entity(self):
        return self._arena

    @property
    def robot(self):
        return self._robot

    @property
    def task_observables(self):
        return self._task_observables

    @property
    def observation_keys(self) -> list[str]:
        """The observables the policy reads (the others are for evaluation)."""
        keys = ["robot_state", "hand_joints", "palm_position", "object_position", "object_orientation", "intent"]
        return keys + (["category"] if self._observe_category else [])

    def _build_observables(self):
        obs = {k: observable.Generic(lambda physics, key=k: self._metric(physics, key)) for k in ("robot_state", "hand_joints", "palm_position", "object_position",
                                 "object_orientation", "intent", "category", "success", "oriented", "diverged",
                                 "target_distances")}
        for o in obs.values():
            o.enabled = True
        self._task_observables = obs

    def _metric(self, physics, key: str) -> np.ndarray:
        if not self._metrics:  # composer reads observables once before the first episode
            self._ensure_bound(physics)
            self._z0 = float(physics.data.xpos[self._prop_bodies[self._active], 2])
            self._update(physics)
        return np.asarray(self._metrics[key], dtype=float)

    def _ensure_bound(self, physics):
        """(Re)bind ids when composer hands over a new Physics (bindings hold weak references)."""
        if self._bound is not physics.data.ptr:
            self._bind(physics)

    def _bind(self, physics):
        self._robot.bind(physics)
        model = physics.model.ptr
        hand = self._robot.hand
        joints = physics.bind(hand.joints)
        self._hand_qpos = np.asarray(joints.qposadr)
        act = physics.bind(hand.actuators)
        joint_of = {int(j): i for i, j in enumerate(joints.element_id)}
        self._act_ids = np.asarray(act.element_id)
        self._act_joint = np.array([joint_of[int(j)] for j in model.actuator_trnid[self._act_ids, 0]])
        self._ctrl_range = model.actuator_ctrlrange[self._act_ids].copy()
        spec = self._hand_spec
        tips = list(spec.fingertips)
        self._tip_ids = np.asarray(physics.bind([hand.fingertip_sites[tips.index(t)]
                                                 for t in self._grasp_tips]).element_id)
        self._frame_id = int(physics.bind(hand.mjcf_model.find("body", spec.frame_body)).element_id)
        self._palm_normal = np.asarray(spec.palm_normal, dtype=float)
        self._prop_joints = [physics.bind(f.freejoint) for f in self._prop_frames]
        self._prop_bodies = [int(physics.bind(f).element_id) for f in self._prop_frames]
        # Which digit each geom of the hand belongs to (-1: palm, wrist, forearm or not the hand)
        self._thumb = list(spec.digits).index(spec.role_digit("thumb"))
        body_digit = np.full(model.nbody, -1)
        for i, bodies in enumerate(spec.digits.values()):
            body_digit[np.asarray(physics.bind([hand.mjcf_model.find("body", b) for b in bodies]).element_id)] = i
        self._digit = body_digit[model.geom_bodyid]
        self._is_tool = [model.geom_bodyid == b for b in self._prop_bodies]
        self._bound = physics.data.ptr

    def action_spec(self, physics):
        n = self._n_arm + self._head.dim
        return specs.BoundedArray((n,), np.float64, -np.ones(n), np.ones(n), name="ee_displacement+hand")

    # ---- episode -------------------------------------------------------------------------------
    def initialize_episode(self, physics, random_state):
        self._ensure_bound(physics)
        pos_noise, yaw_noise, start_noise = self._noise
        self._active = int(random_state.randint(len(self._tools)))
        self._intent = INTENTS.index(self._fixed_intent) if self._fixed_intent else int(random_state.randint(2))
        for i, joint in enumerate(self._prop_joints):  # park the others far below the floor, apart
            joint.qpos = np.array([5.0 + i, 5.0, -1.0, 1.0, 0.0, 0.0, 0.0])
        spec = self._tools[self._active]
        xy = self._tool_pos + random_state.normal(0, pos_noise, 2)
        quat = _yaw_quat(random_state.normal(0, yaw_noise))
        self._prop_joints[self._active].qpos = np.concatenate([[*xy, self._table_top + spec.rest_height + 1e-3], quat])
        self._prop_joints[self._active].qvel = 0.0
        # Palm above the middle of the tool's two targets, palm down, fingers across the tool.
        centre = self._targets[spec.name].mean(0)
        above = np.array([*xy, self._table_top]) + quat_to_matrix(quat) @ centre
        above[2] = self._table_top + self._start_height
        above[:2] += random_state.normal(0, start_noise, 2)
        mount_quat = quat_mul(_yaw_quat(self._hand_yaw), self._hand_spec.world_quat)
        palm_quat = quat_mul(mount_quat, self._palm_quat)
        physics.data.qpos[self._hand_qpos] = 0.0
        physics.data.ctrl[self._act_ids] = np.clip(0.0, *self._ctrl_range.T)
        self._robot.reset(physics, above, palm_quat)
        mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
        self._warnings = _divergence_warnings(physics.data)
        self._z0 = float(physics.data.xpos[self._prop_bodies[self._active], 2])
        self._update(physics)

    def before_step(self, physics, action, random_state):
        d = physics.data.ptr
        dpos, drot, ctrl = self.command(d.xpos[None, self._robot.palm_id], np.asarray(action, dtype=float)[None])
        self._robot.displace(physics, dpos[0], None if drot is None else drot[0])
        self._warnings = _divergence_warnings(d)
        d.ctrl[self._act_ids] = ctrl[0]

    def command(self, palm: np.ndarray, action: np.ndarray):
        """What actions [B, n] do to B worlds whose palms are at ``palm`` [B, 3]: the end-effector
        displacements [B, 3] (the palm target kept inside the workspace), rotations [B, 3] (None
        without ``rotation``) and the hand's actuator controls [B, n_act] (:attr:`ctrl_ids`)."""
        a = np.clip(action, -1.0, 1.0)
        drot = a[:, 3:6] * self._rot_scale if self._rotation else None
        dpos = np.clip(palm + a[:, :3] * self._ee_scale, *self._workspace) - palm
        posture = self._head.to_posture(torch.from_numpy(a[:, self._n_arm:]).float()).double().numpy()
        return dpos, drot, np.clip(posture[:, self._act_joint], self._ctrl_range[:, 0], self._ctrl_range[:, 1])

    @property
    def ctrl_ids(self) -> np.ndarray:
        """The hand's actuators (the controls :meth:`command` returns)."""
        return self._act_ids

    @property
    def episode(self) -> tuple[int, int, float]:
        """This episode's (tool index, intent index, the tool's start height)."""
        return self._active, self._intent, self._z0

    def after_step(self, physics, random_state):
        self._update(physics)

    # ---- measurements --------------------------------------------------------------------------
    def grasped(self, data, active: int) -> bool:
        """The thumb and at least one finger touch tool ``active`` in ``data`` (an ``MjData``); a
        palm, wrist or forearm alone does not count."""
        n = data.ncon
        if n == 0:
            return False
        g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
        tool = self._is_tool[active]
        digits = set(self._digit[g1[tool[g2]]].tolist()) | set(self._digit[g2[tool[g1]]].tolist())
        return self._thumb in digits and bool(digits - {self._thumb, -1})

    def measure(self, frames: Mapping[str, np.ndarray], active, intent, z0, grasped) -> dict[str, np.ndarray]:
        """Observations, reward and outcome of B worlds of this task's model, from their ``MjData``
        fields stacked in ``frames`` (xpos, xquat, xmat, xipos, site_xpos, qpos: [B, ...]) and each
        world's tool index ``active``, ``intent``, start height ``z0`` and :meth:`grasped` [B].

        The one implementation of the reward (module docstring): the composer task calls it with one
        world, :class:`~tasks.tog_batched.BatchedTogEnv` with all of its worlds. Returns the
        observables plus ``reward`` and ``fallen`` (all [B, ...] float64; ``fallen`` bool)."""
        active, intent = np.asarray(active), np.asarray(intent)
        rows = np.arange(len(active))
        bodies = np.asarray(self._prop_bodies)[active]
        obj_pos, obj_quat = frames["xpos"][rows, bodies], frames["xquat"][rows, bodies]
        obj_rot = frames["xmat"][rows, bodies].reshape(-1, 3, 3)
        targets_obj = np.stack([self._targets[self._tools[a].name] for a in active])  # [B, 2, 3] object frame
        target = obj_pos + np.einsum("bij,bj->bi", obj_rot, targets_obj[rows, intent])
        tips = frames["site_xpos"][:, self._tip_ids]
        d_tips = np.linalg.norm(tips - target[:, None], axis=-1).mean(-1)
        d_palm = np.linalg.norm(frames["xipos"][:, self._robot.palm_id] - target, axis=-1)
        grasp_point = np.einsum("bji,bj->bi", obj_rot, tips.mean(1) - obj_pos)
        target_dist = np.linalg.norm(targets_obj - grasp_point[:, None], axis=-1)
        rise = obj_pos[:, 2] - np.asarray(z0, dtype=float)
        grasped = np.asarray(grasped, dtype=bool)
        lifted = (rise > self._lift_height) & grasped
        frame_rot = frames["xmat"][:, self._frame_id].reshape(-1, 3, 3)
        palm_down = -(frame_rot @ self._palm_normal)[:, 2]
        s = self._dist_scale
        r_dist = (1 - np.tanh(d_tips / s)) + (1 - np.tanh(d_palm / s))
        r_lift = np.where(grasped, np.minimum(np.maximum(rise, 0.0) / self._lift_height, 1.0) + self._lift_bonus * lifted, 0.0)
        if self._lift_at_target:
            r_lift = r_lift * (1 - np.tanh(target_dist[rows, intent] / s))
        qpos = frames["qpos"]
        return {
            "reward": np.stack([r_dist, r_lift, palm_down], -1) @ self._w,
            "fallen": obj_pos[:, 2] < self._table_top - self._fall_margin,
            "robot_state": qpos[:, self._robot.state_qpos],
            "hand_joints": qpos[:, self._hand_qpos],
            "palm_position": frames["xpos"][:, self._robot.palm_id],
            "object_position": obj_pos,
            "object_orientation": obj_quat,
            "intent": np.eye(len(INTENTS))[intent],
            "category": np.eye(len(CATEGORIES))[[self._tools[a].category_index() for a in active]],
            "success": lifted.astype(float),
            "oriented": (target_dist[rows, intent] < target_dist[rows, 1 - intent]).astype(float),
            "target_distances": target_dist,  # grasp point to the (use, handoff) targets, m
        }

    def _update(self, physics):
        d = physics.data.ptr
        frames = {k: getattr(d, k)[None] for k in FRAME_FIELDS}
        out = self.measure(frames, [self._active], [self._intent], [self._z0], [self.grasped(d, self._active)])
        self._reward, self._fallen = float(out.pop("reward")[0]), bool(out.pop("fallen")[0])
        self._metrics = {k: v[0] for k, v in out.items()}
        # this step's physics diverged (a MuJoCo bad qpos/qvel/qacc warning): the env ends the episode
        self._metrics["diverged"] = diverged(d, self._warnings)

    def get_reward(self, physics):
        return self._reward

    def should_terminate_episode(self, physics):
        return bool(self._fallen)

    def get_discount(self, physics):
        return 0.0 if self._fallen else 1.0


class _Environment(composer.Environment):
    """composer's Environment, with the observation of a diverging step read after it.

    On a physics error composer ends the episode but returns the previous step's observation (its
    observation schedule counts the substeps that did not run), so the ``diverged`` flag the task set
    in ``after_step`` never reached the policy or the statistics.
    """

    def step(self, action):
        timestep = super().step(action)
        metrics = self.task._metrics
        if timestep.last() and metrics.get("diverged"):
            timestep = timestep._replace(observation={k: np.asarray(metrics[k], dtype=float) if k in metrics else v
                                                      for k, v in timestep.observation.items()})
        return timestep


def make_tog_env(task: Callable[..., TogTask], *, hand, physics: PhysicsOptions, hand_action: HandActionHead,
                 targets: Mapping[str, torch.Tensor], episode_steps: int = 40, seed: int | None = None,
                 tools: Sequence[str] | None = None):
    """The task as a TorchRL env: float32, the policy's observables concatenated into ``observation``,
    episode return / step count tracked.

    ``task`` is the :class:`TogTask` factory (``conf/tog.yaml`` ``task.task``); ``tools`` overrides its tools
    (the unseen variants of Table 6.4).
    """
    from tasks.torchrl_env import make_torchrl_env

    task = task(hand, physics, hand_action, targets, **({"tools": list(tools)} if tools else {}))
    # A diverging step (PPO's exploration can drive the Jaco's OSC into mjWARN_BADQACC) ends the episode
    # with reward and discount 0 and a logged warning, instead of killing a long training run.
    composer_env = _Environment(task, time_limit=episode_steps * task.control_timestep - 1e-9,
                                        random_state=seed, strip_singleton_obs_buffer_dim=True,
                                        recompile_mjcf_every_episode=False, raise_exception_on_physics_error=False)
    return tog_transforms(make_torchrl_env(composer_env), task.observation_keys)


def tog_transforms(env, observation_keys: Sequence[str]):
    """The policy's observables concatenated into ``observation``, episode start, step count and return
    tracked: what both env kinds (:func:`make_tog_envs`, :func:`~tasks.tog_batched.make_batched_tog_env`) add."""
    from torchrl.envs import CatTensors, InitTracker, RewardSum, StepCounter, TransformedEnv

    env = env if isinstance(env, TransformedEnv) else TransformedEnv(env)
    env.append_transform(CatTensors(in_keys=list(observation_keys), out_key="observation", del_keys=False))
    env.append_transform(InitTracker())
    env.append_transform(StepCounter())
    env.append_transform(RewardSum())
    return env


def make_tog_envs(task: Callable[..., TogTask], *, n_envs: int, seed: int, **kwargs):
    """``n_envs`` composer envs (:func:`make_tog_env`, ``env=composer``), env i seeded ``seed * 1000 + i``,
    in a ``SerialEnv`` (one env: the env itself)."""
    if int(n_envs) == 1:
        return make_tog_env(task, seed=seed * 1000, **kwargs)
    return SerialEnvKeepingThreads(int(n_envs), [partial(make_tog_env, task, seed=seed * 1000 + i, **kwargs) for i in range(int(n_envs))])


class SerialEnvKeepingThreads(SerialEnv):
    """TorchRL's ``SerialEnv``, except that closing it leaves torch's thread count alone: TorchRL's
    batched envs raise it on close (by their worker count, meant for ``ParallelEnv``'s workers), and
    PPO's small updates then ran 10-40x slower (2 threads instead of 1 on a shared 2-core machine)."""

    def close(self, *args, **kwargs):
        threads = torch.get_num_threads()
        try:
            return super().close(*args, **kwargs)
        finally:
            torch.set_num_threads(threads)
