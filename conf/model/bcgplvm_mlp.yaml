# Back-constrained GP-LVM synergies, back-constraint: mlp. Latent points X = g(postures),
# trained by maximising the GP marginal likelihood (RBF-ARD kernel + noise), decode = posterior mean.
_target_: tensorsyn.synergy.BCGPLVM
latent_dim: 2
back_constraint: mlp
hidden: [32]            # back-constraint MLP widths
epochs: 300             # full-batch marginal-likelihood steps
pretrain_epochs: 200    # steps fitting g to the PCA coordinates first
lr: 0.01
noise_floor: 0.0001     # lower bound of the noise variance (normalised units)
