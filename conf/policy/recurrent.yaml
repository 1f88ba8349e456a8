# Thesis 6.2: one recurrent layer (GRU / LSTM) then an ELU MLP; 768 / 768-512-256 at scale=paper.
# The hand's action space: joint (every uncoupled joint), pca or vae (a latent point of a synergy
# model trained on the retargeted human grasps, decoded to a posture in the env).
defaults:
  - /model@synergy.pca: pca
  - /model@synergy.vae: vae
  - _self_

action_space: vae               # joint | pca | vae
latent_dim: 2                   # 1..5 (Table 6.2)
latent_margin: 0.1              # action box = training latent box grown by this fraction per side
rnn: gru                        # gru | lstm | none
rnn_hidden: 64
mlp: [64, 64]
critic_mlp: [64, 64]
init_scale: 0.6                 # initial action std (before tanh)
synergy:
  pca: {latent_dim: "${policy.latent_dim}"}
  vae: {latent_dim: "${policy.latent_dim}", epochs: 150}
