# Task-oriented grasping (tasks/tog.py): the TorchRL env of n_envs worlds of the composer task. The
# experiment calls the partial with the hand, physics, action head, grasp targets, n_envs and a seed;
# conf/env/ picks how the worlds are stepped (env=batched: tasks/tog_batched.py, env=composer).
# Reward weights w1 (distance), w2 (lift), w3 (palm down).
_target_: tasks.tog.make_tog_envs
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
