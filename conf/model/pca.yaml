# PCA synergies, closed form (SVD of the centred postures). Instantiate with hand=<HandSpec>.
_target_: tensorsyn.synergy.PCA
latent_dim: 2
