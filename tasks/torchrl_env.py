"""Composer environments as TorchRL environments.

TorchRL's :class:`DMControlWrapper` handles ``dm_control.suite`` environments only: it rejects a
``composer.Environment`` and seeds by writing ``env.task._random``, which composer never reads
(composer draws from the environment's ``random_state``). :class:`ComposerEnv` fixes both.
"""

from __future__ import annotations

from dm_control import composer
from torchrl.envs import DMControlWrapper, DoubleToFloat, TransformedEnv


class ComposerEnv(DMControlWrapper):
    """A ``composer.Environment`` behind TorchRL's dm-control wrapper."""

    def _check_kwargs(self, kwargs: dict):
        if not isinstance(kwargs.get("env"), composer.Environment):
            raise TypeError(f"ComposerEnv wraps a dm_control composer.Environment, got {type(kwargs.get('env'))}")

    @property
    def composer_env(self) -> composer.Environment:
        return self._env

    @property
    def task(self) -> composer.Task:
        return self._env.task

    def _set_seed(self, seed: int | None) -> None:
        if seed is not None:
            self._env.random_state.seed(seed)


def make_torchrl_env(composer_env: composer.Environment, device="cpu", **kwargs) -> TransformedEnv:
    """``ComposerEnv`` with float32 observations and actions (composer's are float64)."""
    return TransformedEnv(ComposerEnv(composer_env, device=device, **kwargs), DoubleToFloat())
