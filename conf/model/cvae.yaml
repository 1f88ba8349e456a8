# Conditional VAE synergies (thesis 3.1.3): encoder and decoder see `condition`, the concatenation
# of these dataset keys, e.g. model.condition_keys=[grasp_type,grasp_size].
_target_: tensorsyn.synergy.CVAE
latent_dim: 2
condition_keys: [object_shape, object_size]
hidden: [64, 64]
epochs: 300
batch_size: 64
lr: 0.001
kl_weight: 0.05
