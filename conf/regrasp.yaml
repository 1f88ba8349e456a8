# Thesis 3.2.3: regrasp trajectories interpolated in every synergy model's 2-D latent space (and in
# joint space), executed by the Shadow hand in MuJoCo, 5 perturbed runs each.
#   python launchers/regrasp.py                                  # the whole experiment (~20 min on 2 cores)
#   python launchers/regrasp.py regrasp.pairs=6 regrasp.models=[pca,cvae,joint]   # ~1-minute smoke run
#   python launchers/regrasp.py regrasp.condition_shift.object_size=-0.5          # + cVAE with firmer grip
#   python launchers/regrasp.py --multirun seed=0,1,2 regrasp.anchor=none,start   # 3 training seeds x both anchors
#   python launchers/report.py report=regrasp sweep_dir=<run or multirun dir>
# Models are trained here, in-process, from the model group's configs placed under `models.<name>`
# (so `models.cvae.kl_weight=0.1` tunes one); `regrasp.models` picks which run ("joint" = the
# joint-space interpolation baseline).
defaults:
  - hand: shadow
  - data: default
  - objects: thesis
  - physics: grasp
  - logger: csv
  - model@models.pca: pca
  - model@models.ae: ae
  - model@models.vae: vae
  - model@models.cvae: cvae
  - model@models.bcgplvm_linear: bcgplvm_linear
  - model@models.bcgplvm_mlp: bcgplvm_mlp
  - model@models.bcgplvm_rbf: bcgplvm_rbf
  - evaluation: chapter3
  - grasp_set: default   # which grasps are paired up (conf/grasp_set/; thesis_round_robin: the thesis-like set)
  - override hydra/output: tensorsyn
  - _self_

seed: 0                  # training seed of every model, and the perturbation streams (common to all models)
progress: true

hydra:
  sweep:
    subdir: ${regrasp.anchor}_s${seed}

regrasp:
  models: [pca, ae, vae, cvae, bcgplvm_linear, bcgplvm_mlp, bcgplvm_rbf, joint]
  models_from: null      # a synergy sweep dir: load each model from its run with the same config, seed and
                         # dataset instead of training it here (e.g. outputs/thesis/chapter3/synergy)
  pairs: null            # null: all ordered pairs (240 for 16 grasps); an int: that many, spread out
  anchor: none           # none: the decoded points D(z_k) of the latent line (thesis 3.1.4), the default;
                         # start (kept variant): the start's reconstruction residual is blended out over the
                         # waypoints, so the trajectory starts at the held grasp and follows the decoded path to
                         # D(E(goal)); both: also ends at the goal (PCA = joint interpolation)
  steps: 10              # waypoints per trajectory (thesis: 10)
  runs: 5                # perturbed executions per trajectory
  condition_shift:       # offsets of condition labels while decoding; a non-zero one adds a variant
    object_size: 0.0     # -0.5: the thesis' firmer-grip cVAE (`cvae@object_size-0.5`) beside plain cvae
  nthread: 2             # mujoco.rollout threads
  chunk: 120             # executions per rollout call
  smoothness_grids: ${smoothness_grids}   # conf/evaluation/chapter3.yaml
  protocol:
    _target_: tensorsyn.regrasp.RegraspConfig
    steps_per_waypoint: 50   # control steps per waypoint (0.1 s at dt 0.002)
    close_time: 0.3          # s, settle: gravity off, actuators press the start grasp
    settle_time: 0.5         # s, settle: gravity on; a start grasp that drops is excluded and counted
    hold_time: 1.0           # s at the goal
    max_drift: 0.03          # m, object motion relative to the palm for a success
    max_rotation: 0.785      # rad (45 deg)
    friction: 0.1            # +-10% on every geom's friction
    position_noise: 0.001    # m per axis on the object's start position
    rotation_noise: 0.02     # rad per axis on its start orientation
    actuator_noise: 0.01     # rad, Gaussian offset per actuator target and waypoint
