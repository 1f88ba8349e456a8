# Clipped PPO (tensorsyn/rl/ppo.py, TorchRL's ClipPPOLoss + GAE); the experiment gives actor and critic.
_target_: tensorsyn.rl.ppo.PPO
_partial_: true
lr: 3.0e-4
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coeff: 1.0e-3
critic_coeff: 0.5
epochs: 8
minibatches: 2
max_grad_norm: 1.0
