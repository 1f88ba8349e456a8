# VAE synergies (thesis 3.1.2): Gaussian encoder, loss = squared joint error + kl_weight * KL.
_target_: tensorsyn.synergy.VAE
latent_dim: 2
condition_keys: []
hidden: [64, 64]
epochs: 300
batch_size: 64
lr: 0.001
kl_weight: 0.05         # per grasp, on postures normalised to unit variance per joint on average
