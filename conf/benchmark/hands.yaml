# The cross-hand synergy benchmark: per hand, its bundled dataset's yield, the seven synergy models at
# latent dims 2 and 4 (reconstruction and smoothness over the independent joints), the regrasp joint
# baseline and the models (latent dim 2, the thesis' regrasping), and a force smoke run.
# docs/results/hands.md: python launchers/report.py report=hands sweep_dir=outputs/benchmarks/hands
_target_: tensorsyn.benchmark.Benchmark
name: hands
axes:
  hand: [shadow, adroit, icub, mpl]
  seed: [0, 1, 2]        # training seeds; the intervals in the report are over these
steps:
  dataset:
    launcher: datagen
    over: [hand]
    args: use_bundled=true hand={hand} progress=false
  synergy:
    launcher: synergy
    over: [hand, seed]
    multirun: true
    args: >-
      hand={hand} seed={seed} model=pca,ae,vae,cvae,bcgplvm_linear,bcgplvm_mlp,bcgplvm_rbf model.latent_dim=2,4
      figures=false progress=false
  regrasp:
    launcher: regrasp
    over: [hand, seed]
    # the default set's thumb-opposed types on the box's large side, 5 grasps on every hand (the MPL's
    # dataset has 5 there, the thesis 16): all 20 ordered pairs x 5 perturbed executions per model
    args: >-
      hand={hand} seed={seed} grasp_set.n_grasps=5 regrasp.models_from={out}/{hand}/synergy progress=false
  force:
    launcher: force
    over: [hand]
    args: hand={hand} smoke=true
