"""The recurrent actor-critic of thesis 6.2: RNN (GRU or LSTM) then an ELU MLP, TanhNormal actions.

The actor reads ``observation`` (the task's observables concatenated), runs one recurrent layer
and an MLP (768-512-256 at ``scale=paper``) into the location and scale of a tanh-squashed
Gaussian over the action in [-1, 1]; its scale (the standard deviation before tanh) is
``softplus + min_scale``, so it never falls below ``min_scale`` (one chapter-6 run whose std
could shrink to 0.01 collapsed: entropy 1.6 -> -23). The critic is an MLP on the same
observation (it is not rolled out, so it needs no memory to be trained). ``recurrent`` is a
factory of a TorchRL recurrent module (``policy.recurrent`` of ``conf/tog.yaml``: ``torchrl.modules.GRUModule``
or ``LSTMModule``), or None for a feed-forward actor.

Its keys follow the TensorDict key contract (:mod:`tensorsyn.contracts`): ``set_keys`` remaps the
observation, embedding, distribution parameters, action, log-probability and value keys (the
recurrent state keys are TorchRL's, set by its primer), rebuilding ``actor`` and ``critic`` around the
same networks, so call it before handing them to PPO.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictModuleBase, TensorDictSequential
from tensordict.utils import NestedKey
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

from tensorsyn.contracts import KeyContract, check_present, check_width

OBSERVATION = "observation"
EMBEDDING = "embedding"


class ActorCritic(KeyContract, TensorDictModuleBase):
    """``actor`` (recurrent + MLP, TanhNormal in [-1, 1]), ``critic`` (MLP) and ``recurrent`` (or None).

    Built by the experiment once the env's specs give ``obs_dim`` and ``act_dim``. As a module it runs
    the actor then the critic (TorchRL's ``ActorCriticWrapper``), after checking the observation's width.
    """

    @dataclasses.dataclass
    class _AcceptedKeys:
        observation: NestedKey = OBSERVATION
        embedding: NestedKey = EMBEDDING
        loc: NestedKey = "loc"
        scale: NestedKey = "scale"
        action: NestedKey = "action"
        log_prob: NestedKey = "action_log_prob"
        value: NestedKey = "state_value"

    def __init__(self, obs_dim: int, act_dim: int, *, recurrent: Callable | None, mlp: Sequence[int],
                 critic_mlp: Sequence[int], init_scale: float, min_scale: float = 0.1):
        super().__init__()
        if not 0 < min_scale < init_scale:
            raise ValueError(f"policy.min_scale={min_scale} must be in (0, policy.init_scale={init_scale})")
        self.obs_dim = int(obs_dim)
        self.recurrent = None if recurrent is None else recurrent(input_size=obs_dim, in_key=OBSERVATION, out_key=EMBEDDING)
        head_in = obs_dim if self.recurrent is None else next(self.recurrent.children()).hidden_size  # the torch GRU / LSTM
        self.head_net = nn.Sequential(MLP(in_features=head_in, out_features=2 * act_dim, num_cells=list(mlp), activation_class=nn.ELU),
                                      NormalParamExtractor(scale_mapping=f"biased_softplus_{init_scale}_{min_scale}"))
        self.critic_net = MLP(in_features=obs_dim, out_features=1, num_cells=list(critic_mlp), activation_class=nn.ELU)
        self._init_keys()

    def _on_set_keys(self, remap: dict) -> None:
        if self.recurrent is not None:  # its first in / out key is ours, the rest TorchRL's recurrent state
            self.recurrent.in_keys = [self.tensor_keys.observation, *self.recurrent.in_keys[1:]]
            self.recurrent.out_keys = [self.tensor_keys.embedding, *self.recurrent.out_keys[1:]]

    def _keys_in_out(self):
        """Builds ``actor`` and ``critic`` around the networks under the current keys."""
        k = self.tensor_keys
        head = TensorDictModule(self.head_net, in_keys=[k.embedding if self.recurrent is not None else k.observation],
                                out_keys=[k.loc, k.scale])
        body = TensorDictSequential(self.recurrent, head) if self.recurrent is not None else head
        self.actor = ProbabilisticActor(body, in_keys={"loc": k.loc, "scale": k.scale}, out_keys=[k.action],
                                        distribution_class=TanhNormal, distribution_kwargs={"low": -1.0, "high": 1.0},
                                        return_log_prob=True, log_prob_key=k.log_prob)
        self.critic = ValueOperator(self.critic_net, in_keys=[k.observation], out_keys=[k.value])
        return list(dict.fromkeys([*self.actor.in_keys, *self.critic.in_keys])), [*self.actor.out_keys, *self.critic.out_keys]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        check_present(tensordict, self.in_keys, "ActorCritic")
        check_width(tensordict, self.tensor_keys.observation, self.obs_dim, "the task's observables, concatenated", "ActorCritic")
        return self.critic(self.actor(tensordict))

    def primer(self):
        """The env transform that adds the recurrent state to reset observations (None without one)."""
        return None if self.recurrent is None else self.recurrent.make_tensordict_primer()


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


__all__ = ["ActorCritic", "count_parameters", "OBSERVATION"]
