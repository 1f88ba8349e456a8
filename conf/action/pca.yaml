# A PCA synergy space fitted on the retargeted human grasps (tensorsyn/rl/action_space.py).
#   python launchers/tog.py action=pca action.model.latent_dim=4
defaults:
  - /model@model: pca
  - _self_
_target_: tensorsyn.rl.action_space.SynergyActionHead
_partial_: true
margin: 0.1                     # action box = training latent box grown by this fraction per side
model:
  _partial_: true               # the head builds it with the hand, then fits it
  latent_dim: 2
