"""The recurrent actor-critic of thesis 6.2: RNN (GRU or LSTM) then an ELU MLP, TanhNormal actions.

The actor reads ``observation`` (the task's observables concatenated), runs one recurrent layer
and an MLP (768-512-256 at ``scale=paper``) into the location and scale of a tanh-squashed
Gaussian over the action in [-1, 1]; its scale (the standard deviation before tanh) is
``softplus + min_scale``, so it never falls below ``min_scale`` (one chapter-6 run whose std
could shrink to 0.01 collapsed: entropy 1.6 -> -23). The critic is an MLP on the same
observation (it is not rolled out, so it needs no memory to be trained). ``recurrent`` is a
factory of a TorchRL recurrent module (``conf/policy/recurrent.yaml``: ``torchrl.modules.GRUModule``
or ``LSTMModule``), or None for a feed-forward actor.
"""

from __future__ import annotations

from typing import Callable, Sequence

from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

OBSERVATION = "observation"
EMBEDDING = "embedding"


class ActorCritic:
    """``actor`` (recurrent + MLP, TanhNormal in [-1, 1]), ``critic`` (MLP) and ``recurrent`` (or None).

    Built by the experiment once the env's specs give ``obs_dim`` and ``act_dim``.
    """

    def __init__(self, obs_dim: int, act_dim: int, *, recurrent: Callable | None, mlp: Sequence[int],
                 critic_mlp: Sequence[int], init_scale: float, min_scale: float = 0.1):
        if not 0 < min_scale < init_scale:
            raise ValueError(f"policy.min_scale={min_scale} must be in (0, policy.init_scale={init_scale})")
        self.recurrent = None if recurrent is None else recurrent(input_size=obs_dim, in_key=OBSERVATION, out_key=EMBEDDING)
        head_in = obs_dim if self.recurrent is None else next(self.recurrent.children()).hidden_size  # the torch GRU / LSTM
        net = nn.Sequential(MLP(in_features=head_in, out_features=2 * act_dim, num_cells=list(mlp), activation_class=nn.ELU),
                            NormalParamExtractor(scale_mapping=f"biased_softplus_{init_scale}_{min_scale}"))
        head = TensorDictModule(net, in_keys=[EMBEDDING if self.recurrent is not None else OBSERVATION], out_keys=["loc", "scale"])
        body = TensorDictSequential(self.recurrent, head) if self.recurrent is not None else head
        self.actor = ProbabilisticActor(body, in_keys=["loc", "scale"], out_keys=["action"], distribution_class=TanhNormal,
                                        distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)
        self.critic = ValueOperator(MLP(in_features=obs_dim, out_features=1, num_cells=list(critic_mlp), activation_class=nn.ELU),
                                    in_keys=[OBSERVATION])

    def primer(self):
        """The env transform that adds the recurrent state to reset observations (None without one)."""
        return None if self.recurrent is None else self.recurrent.make_tensordict_primer()


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


__all__ = ["ActorCritic", "count_parameters", "OBSERVATION"]
