"""Many worlds of the task-oriented grasping task in one TorchRL env (``env=batched``).

:class:`BatchedTogEnv` holds ``n_envs`` ``MjData`` of the composer task's compiled model and steps
them together; what a step means is the composer task's: :meth:`TogTask.command` turns the actions
into palm displacements and hand controls, :meth:`FloatingRobot.moved_target` moves the base
targets, :meth:`TogTask.measure` computes every world's observations and reward in one call (the
composer task calls the same methods with one world). A world is reset by the composer
environment's episode hooks (``make_tog_env``'s, with the world's own random state), and its
``MjData`` copied, so episodes start as the composer env's do. Physics advances the way dm-control's legacy
step does (``mj_step2``, ``mj_step``, ``mj_step1``: positions and contacts are up to date when the
task measures), so observations and rewards equal the composer env's for the same seeds and actions
(``tests/test_tog_batched.py``). The only difference: composer stops a world's step at the physics
substep that raised a MuJoCo warning, this env after the control step's last substep; either way
that step ends the episode with reward 0 and discount 0.

What it saves is the per-world Python of composer, its observation updater, the TorchRL wrapper and
the transforms (once per batch instead of once per world). The floating robot only: the Jaco's
operational space controller keeps per-arm state in Python (``env=composer`` for ``robot=jaco``).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl._utils import seed_generator
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from tasks.arm import FloatingRobot
from tasks.tog import FRAME_FIELDS, TogTask, _divergence_warnings, diverged, make_tog_env, tog_transforms
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import HandActionHead


class BatchedTogEnv(EnvBase):
    """``len(seeds)`` worlds of ``template``'s task (a :func:`~tasks.tog.make_tog_env` env), world i
    drawing its episodes from ``RandomState(seeds[i])`` as a composer env of that seed does.

    ``nthread`` > 1 steps the worlds on that many threads (MuJoCo releases the GIL while it steps).
    """

    def __init__(self, template, seeds: Sequence[int], *, nthread: int = 1):
        base = template.base_env
        self._composer = base.composer_env
        self.task: TogTask = self._composer.task
        self.robot = self.task.robot
        if not isinstance(self.robot, FloatingRobot):
            raise ValueError(f"env=batched steps robot=floating only (got robot={self.robot.name}: its controller keeps "
                             f"per-arm state in Python); use env=composer")
        n = len(seeds)
        super().__init__(batch_size=torch.Size([n]), device="cpu")
        self._template = template  # closing it (when collected) would free the physics
        self._composer.reset()  # composer compiles its model again on the first reset: the model is final after it
        self._model = self._composer.physics.model.ptr
        self._datas = [mujoco.MjData(self._model) for _ in range(n)]
        self._rngs = [np.random.RandomState(s) for s in seeds]
        self._n_sub = int(round(self.task.control_timestep / self.task.physics_timestep))
        self._time_limit = self._composer._time_limit
        self._pool = ThreadPoolExecutor(nthread) if nthread > 1 else None
        self._chunks = np.array_split(np.arange(n), max(nthread, 1))
        self._active, self._intent = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
        self._z0, self._bad = np.zeros(n), np.zeros(n, dtype=int)
        self._shapes = {k: tuple(s.shape) for k, s in base.observation_spec.items()}
        self._obs = {k: np.zeros((n, *shape)) for k, shape in self._shapes.items()}
        self.observation_spec = Composite({k: Unbounded(shape=(n, *s), dtype=torch.float32) for k, s in self._shapes.items()},
                                          shape=(n,))
        dim = base.action_spec.shape[-1]
        self.action_spec = Bounded(-1.0, 1.0, shape=(n, dim), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(n, 1), dtype=torch.float32)
        self.done_spec = Composite({k: Categorical(2, shape=(n, 1), dtype=torch.bool) for k in ("done", "terminated", "truncated")},
                                   shape=(n,))

    # ---- worlds ----------------------------------------------------------------------------------
    def _reset_world(self, i: int) -> None:
        """Composer's episode initialisation (``Environment.reset`` without its observation updater,
        which this env does not read) with world i's random state, then its ``MjData`` copied."""
        env = self._composer
        with env.physics.reset_context():
            env._hooks.initialize_episode(env._physics_proxy, self._rngs[i])
        d = self._datas[i]
        mujoco.mj_copyData(d, self._model, env.physics.data.ptr)
        self._active[i], self._intent[i], self._z0[i] = self.task.episode
        self._bad[i] = _divergence_warnings(d)

    def _advance(self, worlds: np.ndarray) -> None:
        """One control step of ``worlds``, as dm-control's legacy ``Physics.step`` does it per substep."""
        m, n_sub = self._model, self._n_sub
        for i in worlds:
            d = self._datas[i]
            mujoco.mj_step2(m, d)
            if n_sub > 1:
                mujoco.mj_step(m, d, n_sub - 1)
            mujoco.mj_step1(m, d)

    def _measure(self, worlds: np.ndarray) -> dict[str, np.ndarray]:
        datas = [self._datas[i] for i in worlds]
        frames = {k: np.stack([getattr(d, k) for d in datas]) for k in FRAME_FIELDS}
        active = self._active[worlds]
        grasped = [self.task.grasped(d, a) for d, a in zip(datas, active)]
        out = self.task.measure(frames, active, self._intent[worlds], self._z0[worlds], grasped)
        out["diverged"] = np.array([diverged(d, b) for d, b in zip(datas, self._bad[worlds])])
        for k in self._obs:
            self._obs[k][worlds] = out[k].reshape(len(worlds), *self._shapes[k])
        return out

    def _observation(self) -> dict[str, torch.Tensor]:
        return {k: torch.as_tensor(v, dtype=torch.float32) for k, v in self._obs.items()}

    # ---- TorchRL ---------------------------------------------------------------------------------
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        n = self.batch_size[0]
        mask = None if tensordict is None else tensordict.get("_reset", None)
        worlds = np.arange(n) if mask is None else np.flatnonzero(mask.reshape(n).numpy())
        for i in worlds:
            self._reset_world(i)
        if len(worlds):
            self._measure(worlds)
        false = torch.zeros(n, 1, dtype=torch.bool)
        return TensorDict({**self._observation(), "done": false, "terminated": false.clone(), "truncated": false.clone()},
                          batch_size=self.batch_size)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        n, datas, mocap = self.batch_size[0], self._datas, self.robot.mocap_id
        action = tensordict["action"].detach().numpy().astype(float)
        palm = np.stack([d.xpos[self.robot.palm_id] for d in datas])
        dpos, drot, ctrl = self.task.command(palm, action)
        base = np.stack([d.qpos[self.robot.state_qpos] for d in datas])
        pos, quat = self.robot.moved_target(base, np.stack([d.mocap_pos[mocap] for d in datas]),
                                            np.stack([d.mocap_quat[mocap] for d in datas]), dpos, drot)
        warnings = []
        for i, d in enumerate(datas):
            d.mocap_pos[mocap], d.mocap_quat[mocap] = pos[i], quat[i]
            d.ctrl[self.task.ctrl_ids] = ctrl[i]
            self._bad[i] = _divergence_warnings(d)
            warnings.append(d.warning.number.copy())
        if self._pool is None:
            self._advance(np.arange(n))
        else:
            list(self._pool.map(self._advance, self._chunks))
        out = self._measure(np.arange(n))
        # what dm-control calls a physics error: any MuJoCo warning raised during the step
        error = np.array([(d.warning.number > w).any() for d, w in zip(datas, warnings)])
        fallen = out["fallen"] | error
        last = fallen | np.array([d.time >= self._time_limit for d in datas])
        reward = np.where(error, 0.0, out["reward"])
        terminated = torch.as_tensor(last & fallen).reshape(n, 1)
        truncated = torch.as_tensor(last & ~fallen).reshape(n, 1)
        return TensorDict({**self._observation(), "reward": torch.as_tensor(reward, dtype=torch.float32).reshape(n, 1),
                           "done": terminated | truncated, "terminated": terminated, "truncated": truncated},
                          batch_size=self.batch_size)

    def _set_seed(self, seed: int | None) -> None:
        """World i from the i-th seed of TorchRL's seed chain (a ``SerialEnv`` of composer envs seeds
        its envs the same way)."""
        if seed is None:
            return
        for rng in self._rngs:
            rng.seed(seed)
            seed = seed_generator(seed)

    def close(self, *, raise_if_closed: bool = True) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        self._template.close()
        super().close(raise_if_closed=raise_if_closed)


def make_batched_tog_env(task: Callable[..., TogTask], *, hand, physics: PhysicsOptions, hand_action: HandActionHead,
                         targets: Mapping[str, torch.Tensor], episode_steps: int, n_envs: int, seed: int,
                         tools: Sequence[str] | None = None, nthread: int = 1):
    """``n_envs`` worlds of the task in one :class:`BatchedTogEnv` (``env=batched``), world i seeded
    ``seed * 1000 + i`` as :func:`~tasks.tog.make_tog_envs` seeds its composer envs; the same
    transforms as :func:`~tasks.tog.make_tog_env`."""
    template = make_tog_env(task, hand=hand, physics=physics, hand_action=hand_action, targets=targets,
                            episode_steps=episode_steps, seed=seed * 1000, tools=tools)
    env = BatchedTogEnv(template, [seed * 1000 + i for i in range(int(n_envs))], nthread=nthread)
    return tog_transforms(env, env.task.observation_keys)
