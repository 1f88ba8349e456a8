"""The recurrent actor-critic of thesis 6.2: RNN (GRU or LSTM) then an ELU MLP, TanhNormal actions.

The actor reads ``observation`` (the task's observables concatenated), runs one recurrent layer
and an MLP (768-512-256 at ``scale=paper``) into the location and scale of a tanh-squashed
Gaussian over the action in [-1, 1]. The critic is an MLP on the same observation (it is not
rolled out, so it needs no memory to be trained). ``rnn: none`` drops the recurrent layer.
"""

from __future__ import annotations

from typing import Sequence

from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MLP, GRUModule, LSTMModule, ProbabilisticActor, TanhNormal, ValueOperator

OBSERVATION = "observation"
EMBEDDING = "embedding"


def build_recurrent(kind: str, obs_dim: int, hidden: int):
    """The recurrent layer as a TensorDictModule (``observation`` -> ``embedding``), or None."""
    if kind == "none":
        return None
    cls = {"gru": GRUModule, "lstm": LSTMModule}.get(kind)
    if cls is None:
        raise ValueError(f"policy.rnn={kind!r}: expected gru, lstm or none")
    return cls(input_size=obs_dim, hidden_size=hidden, in_key=OBSERVATION, out_key=EMBEDDING)


def build_actor_critic(obs_dim: int, act_dim: int, *, rnn: str = "gru", rnn_hidden: int = 64,
                       mlp: Sequence[int] = (64, 64), critic_mlp: Sequence[int] = (64, 64),
                       init_scale: float = 0.6) -> tuple[ProbabilisticActor, ValueOperator, object]:
    """(actor, critic, recurrent layer or None). The actor's TanhNormal is bounded to [-1, 1]."""
    recurrent = build_recurrent(rnn, obs_dim, rnn_hidden)
    head_in = rnn_hidden if recurrent is not None else obs_dim
    net = nn.Sequential(MLP(in_features=head_in, out_features=2 * act_dim, num_cells=list(mlp), activation_class=nn.ELU),
                        NormalParamExtractor(scale_mapping=f"biased_softplus_{init_scale}"))
    head = TensorDictModule(net, in_keys=[EMBEDDING if recurrent is not None else OBSERVATION], out_keys=["loc", "scale"])
    body = TensorDictSequential(recurrent, head) if recurrent is not None else head
    actor = ProbabilisticActor(body, in_keys=["loc", "scale"], out_keys=["action"], distribution_class=TanhNormal,
                               distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)
    critic = ValueOperator(MLP(in_features=obs_dim, out_features=1, num_cells=list(critic_mlp), activation_class=nn.ELU),
                           in_keys=[OBSERVATION])
    return actor, critic, recurrent


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


__all__ = ["build_actor_critic", "build_recurrent", "count_parameters", "OBSERVATION"]
