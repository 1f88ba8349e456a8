# Chapter 3: train one synergy model on the dataset, evaluate reconstruction error and latent
# smoothness (thesis 3.1.1), draw the decoded grid and the latent scatter.
#   python launchers/synergy.py model=cvae model.latent_dim=2
#   python launchers/synergy.py --multirun model=pca,ae,vae,cvae,bcgplvm_rbf 'model.latent_dim=range(1,25)' figures=false
#   python launchers/report.py sweep_dir=outputs/multirun/synergy/<date>
#   python launchers/synergy.py model=pca evaluation.joints=all   # metrics over every posture entry (default: the independent joints)
defaults:
  - hand: shadow
  - data: default
  - model: cvae
  - logger: csv
  - evaluation: chapter3     # smoothness_grids
  - override hydra/output: tensorsyn
  - _self_

seed: 0
figures: true            # decoded 5x5 grid (MuJoCo render) + latent scatter, 2-D latents only
progress: true

hydra:
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}_${hydra:runtime.choices.model}
  sweep:
    subdir: ${hydra:runtime.choices.model}_d${model.latent_dim}
