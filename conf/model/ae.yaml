# Auto-encoder synergies: ELU MLP encoder/decoder, squared joint error.
_target_: tensorsyn.synergy.AE
latent_dim: 2
condition_keys: []
hidden: [64, 64]        # encoder widths; the decoder mirrors them
epochs: 300
batch_size: 64
lr: 0.001
