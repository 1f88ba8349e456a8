# Clipped PPO (tensorsyn/rl/ppo.py, TorchRL's ClipPPOLoss + GAE); the experiment gives actor and critic.
_target_: tensorsyn.rl.ppo.PPO
_partial_: true
lr: 3.0e-4
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coeff: 1.0e-3            # loss_entropy = -entropy_coeff * entropy (enters the total loss)
critic_coeff: 0.5
epochs: 8
minibatches: 2
max_grad_norm: 1.0
min_entropy: -3.0               # nats per action dimension: an update below it stops the run (EntropyCollapse);
                                # a Gaussian at the std floor policy.min_scale=0.1 has 0.5 log(2 pi e) + log 0.1 = -0.88
