# Chapter 6: task-oriented grasping with PPO in the synergy action space.
#   python launchers/tog.py                                   # CPU default: floating hand, 6-DoF palm, three tools, VAE d=2
#   python launchers/tog.py robot=jaco env=composer train.n_envs=8 eval.n_envs=10   # the Kinova Jaco (6 DoF;
#                                                             the thesis: a Kinova Gen3, 7 DoF)
#   python launchers/tog.py action=joint                      # baseline: every joint (the wrist held, as pca/vae)
# The chapter's tables, equal frames per run (no wall-clock cap), two jobs at a time on 2 cores:
#   python launchers/tog.py --multirun hydra/launcher=local_pool train.max_minutes=null eval.variants=true \
#       action=joint,pca,vae seed=0,1                                                  # Table 6.1 (+6.4)
#   python launchers/tog.py --multirun ... 'action.model.latent_dim=range(1,6)'        # Table 6.2
#   python launchers/tog.py --multirun ... task.task.observe_category=true,false     # Table 6.3
#   python launchers/tog.py scale=paper collector=ray         # 2048 envs, 20k epochs, GRU 768
#   python launchers/tog.py dry_run=true                      # build everything, one update, exit
#   python launchers/report.py report=tog sweep_dir=outputs/multirun/tog/<date>
defaults:
  - hand: shadow
  - physics: grasp
  - retarget: ${hand}            # conf/retarget/<hand>.yaml: human keypoints -> this hand
  - robot: floating
  - action: vae
  - env: batched                # how the worlds are stepped: the factory of `task` below (conf/env/; robot=jaco: env=composer)
  - collector: process           # every core in one run (one worker per core); direct: one process
  - logger: csv
  - _self_
  - scale: default              # default | paper (conf/scale/): the experiment's size, by name
  - tog_sizes: ${scale}         # last: TOG's sizes at that scale (conf/tog_sizes/) override this file's
  - override hydra/output: tensorsyn

seed: 0
dry_run: false
progress: true
grasps:                         # the human grasps on the tools (tensorsyn/rl/experiment.py human_grasps)
  _target_: tensorsyn.rl.experiment.human_grasps
  _partial_: true
  seed: ${seed}
  demonstrations:               # procedural stand-in for ContactPose (tensorsyn/data/demonstrations.py)
    n_participants: 50
    grasps_per_session: 5
    consistency: 0.85
  contactpose_root: null        # a local ContactPose copy: use it instead of the demonstrations
  contactpose_objects: null     # ContactPose object names, one per tool (training tools, categories, variants)
physics:
  timestep: 0.005               # 5 ms (agrees with 2 ms on 59/64 grasp holds), 8 substeps
train:
  n_envs: 32                    # worlds per batch (env=batched: one env; env=composer: a SerialEnv, 8 there)
  steps_per_batch: ${task.episode_steps}   # T: one episode per env per batch
  iterations: 800               # PPO epochs (thesis: 20,000); 800 x 32 x 40 = 1.02M frames
  max_minutes: 30               # wall-clock cap (null: none); stops after that iteration. Comparisons: null,
                                # so every run gets the same frames whatever the machine's load
  eval_every: 25                # iterations between deterministic evaluations (eval.periodic_episodes); the best
                                # is kept (checkpoint_best.pt) and is the policy the tables use (0: the last)
  checkpoint_every: 10          # checkpoint_last.pt; also rewrites curve.csv
  resume: false                 # true: continue from hydra.run.dir's checkpoint_last.pt (same overrides)
eval:
  episodes: 1000                # final evaluation of the best and the last policy (thesis: 5000)
  periodic_episodes: 50         # each train.eval_every evaluation
  n_envs: 50                    # worlds per evaluation rollout (env=composer: 10)
  random_baseline: true         # the same evaluation with a uniformly random policy
  variants: false               # also the three unseen variants per trained category (Table 6.4)

# Task-oriented grasping (tasks/tog.py): the TorchRL env of n_envs worlds of the composer task. The
# experiment calls the partial with the hand, physics, action head, grasp targets, n_envs and a seed.
# Its _target_ is the env group's (conf/env/): how the worlds are stepped (env=batched: tasks/tog_batched.py,
# env=composer: tasks/tog.py make_tog_envs).
# Reward weights w1 (distance), w2 (lift), w3 (palm down).
task:
  _partial_: true
  episode_steps: 40               # 40 x 8 x 5 ms = 1.6 s
  task:
    _target_: tasks.tog.TogTask
    _partial_: true
    robot: ${robot}
    tools: [hammer, flashlight, bulb]   # training tools, as the thesis (6.2); each one drawn per episode
    n_substeps: 8                 # frame skip
    table_height: 0.3
    table_size: [0.35, 0.45, 0.02]
    table_pos: [0.55, 0.0]
    tool_pos: [0.55, 0.0]
    position_noise: 0.02          # m, Gaussian, x and y
    yaw_noise: 0.2                # rad, Gaussian
    start_height: 0.12            # m above the table: where the palm starts
    start_noise: 0.02
    hand_yaw: -1.5708             # palm down, fingers across the tool
    ee_scale: 0.015               # m per step at action 1
    # The palm action (thesis 6.1.2: "a 6-DoF pose for the end-effector"): 3 translations (ee_scale) and
    # a world-frame rotation vector about the palm (rot_scale per axis), per step. false: translation only.
    # The arm owns the wrist for every action head: joint, pca and vae all hold the hand's fixed_joints
    # (the Shadow's WRJ1, WRJ0) at 0. The retargeted human grasps leave the wrist unset, so a synergy
    # head cannot command it; the joint head driving it gave that baseline two orientation DoFs the
    # synergy spaces lacked, and with a 6-DoF palm they duplicate what the arm already commands.
    rotation: true
    rot_scale: 0.05               # rad per step at action 1 (40 steps: up to 2 rad)
    observe_category: true        # false: the Table 6.3 ablation
    weights: [1.0, 2.0, 0.2]      # w1, w2, w3
    dist_scale: 0.1               # m, in 1 - tanh(d / dist_scale)
    lift_height: 0.05             # m
    lift_bonus: 1.0
    lift_at_target: true          # lift terms x (1 - tanh(grasp point to the intent's target / dist_scale))
    fall_margin: 0.05
    workspace_height: 0.3         # m: the palm is commanded only over the table, up to this high above it
    condim: 4
    intent: null                  # null: drawn per episode

# Thesis 6.2: one recurrent layer (GRU; LSTM with recurrent._target_=torchrl.modules.LSTMModule,
# none with recurrent=null) then an ELU MLP; 768 / 768-512-256 at scale=paper.
# The experiment calls the partial with the env's observation and action sizes.
policy:
  _target_: tensorsyn.rl.policy.ActorCritic
  _partial_: true
  recurrent:
    _target_: torchrl.modules.GRUModule
    _partial_: true
    hidden_size: 64
  mlp: [64, 64]
  critic_mlp: [64, 64]
  init_scale: 0.6                 # initial action std (before tanh)
  min_scale: 0.1                  # its lower bound: softplus + min_scale, so the std cannot collapse
# Clipped PPO (tensorsyn/rl/ppo.py, TorchRL's ClipPPOLoss + GAE); the experiment gives actor and critic.
ppo:
  _target_: tensorsyn.rl.ppo.PPO
  _partial_: true
  lr: 3.0e-4
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 1.0e-3            # loss_entropy = -entropy_coeff * entropy (enters the total loss)
  critic_coeff: 0.5
  epochs: 8
  minibatches: 2
  max_grad_norm: 1.0
  min_entropy: -3.0               # nats per action dimension: an update below it stops the run (EntropyCollapse);
                                  # a Gaussian at the std floor policy.min_scale=0.1 has 0.5 log(2 pi e) + log 0.1 = -0.88

hydra:
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}_${hydra:runtime.choices.action}
  sweep:
    subdir: ${hydra:job.num}_${hydra:runtime.choices.action}_cat${task.task.observe_category}_s${seed}
