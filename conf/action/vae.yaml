# The thesis' action space: the latent space of a VAE synergy fitted on the retargeted human
# grasps (tensorsyn/rl/action_space.py). Table 6.2 sweeps action.model.latent_dim=1..5.
defaults:
  - /model@model: vae
  - _self_
_target_: tensorsyn.rl.action_space.SynergyActionHead
_partial_: true
margin: 0.1                     # action box = training latent box grown by this fraction per side
model:
  _partial_: true               # the head builds it with the hand, then fits it
  latent_dim: 2
  epochs: 150
