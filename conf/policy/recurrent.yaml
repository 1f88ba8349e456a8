# Thesis 6.2: one recurrent layer (GRU; LSTM with recurrent._target_=torchrl.modules.LSTMModule,
# none with recurrent=null) then an ELU MLP; 768 / 768-512-256 at scale=paper.
# The experiment calls the partial with the env's observation and action sizes.
_target_: tensorsyn.rl.policy.ActorCritic
_partial_: true
recurrent:
  _target_: torchrl.modules.GRUModule
  _partial_: true
  hidden_size: 64
mlp: [64, 64]
critic_mlp: [64, 64]
init_scale: 0.6                 # initial action std (before tanh)
min_scale: 0.1                  # its lower bound: softplus + min_scale, so the std cannot collapse
