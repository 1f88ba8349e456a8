# Generate (or load) the precision-grasp dataset and print its summary.
#   python launchers/datagen.py dataset.grasps_per_cell=3 seed=3
#   python launchers/datagen.py use_bundled=true         # just summarise the shipped dataset
defaults:
  - hand: shadow
  - objects: thesis
  - physics: grasp
  - logger: csv
  - override hydra/output: tensorsyn
  - _self_

seed: 0
use_bundled: false     # load the dataset shipped in the package instead of generating
write_bundled: false   # also install the generated dataset as the package's bundled one
check_bundled: false   # regenerate and compare fingerprints with the bundled dataset
export_csv: null       # with use_bundled=true: also write its verified grasps to this CSV (the user-grasp format)
progress: true
shards_root: outputs/datagen/shards   # resumable checkpoints (IK batches, verification chunks), one folder per config
# The precision-grasp synthesizer (tensorsyn/data/synthesizer.py): the hand's grasp types x objects x sides.
dataset:
  _target_: tensorsyn.data.synthesizer.SynthesisConfig
  grasps_per_cell: 8
  attempts_per_grasp: 4    # with habits: null, independent IK tries per wanted grasp
  habits: 16               # approaches (spins about the side axis) tried per cell; the first within the IK
                           # tolerances that holds in physics is the cell's habit, repeated grasps_per_cell - 1 times with small noise
                           # (an operator's repeats). null: independent tries (precision-synth-3's scheme)
  grasp_types: null        # null = all of the hand's grasp types; e.g. [tripod,tip_pinch]
  objects: null            # null = every object of the `objects` group with in_dataset: true
  ik_batch: 512
  ik:
    iterations: 300        # Adam steps to the contact posture
    squeeze_iterations: 120 # then steps of the squeeze (posture only, at half lr_posture)
    lr_posture: 0.08       # Adam learning rates: the joint logits (a sigmoid maps each to its joint's range),
    lr_position: 0.004     # the object's position offset in the hand frame (m)
    lr_rotation: 0.05      # and its rotation increment (axis-angle, rad)
    squeeze: 0.012         # m the commanded pads press into the object
    rest_noise: 0.05       # rad of per-repeat noise on the idle fingers' type pose (precision-synth-3: 0.15)
    spin_noise: 3.1416     # rad, a habit's spin about the side axis is uniform in +-spin_noise
    repeat_spin_noise: 0.05 # rad, a repeat's spin about its habit's
    tol_surface: 0.002
    tol_normal: 0.6
    tol_penetration: 0.003 # m, deepest collision-capsule penetration at the contact posture
    contact_slack: 0.003   # m, how far the contact segments may sink in at the contact posture
    tol_imbalance: 0.3    # |sum of the two sides' mean pad normals| (net force of a unit squeeze)
    tol_torque: 0.006     # m, net torque of a unit squeeze about the object centre (twist)
    # Weights of the IK energy's terms (tensorsyn/data/grasp_ik.py; lengths in m, angles in rad):
    w_surface: 1.0e4      # squared distance of each contact point to the object's surface
    w_normal: 2.0         # 1 + cos(pad normal, outward surface normal): the pads face the object
    w_side: 1.0e4         # squared shortfall of a contact's depth on its own side (past a quarter of the width)
    w_balance: 2.0        # squared net force of a unit squeeze (tol_imbalance's statistic)
    w_torque: 5000.0      # squared net torque of a unit squeeze about the object centre (tol_torque's)
    w_penetration: 1.0e4  # squared depth of the collision capsules closer than 1 mm to the object
    w_rest: 0.05          # squared deviation of the joints the grasp type's `rest` names from that (noisy) pose
  # The IK length tolerances above are the Shadow hand's; another hand gets them scaled by its size
  # (tensorsyn/data/tolerances.py): each tolerance of `scale` x (hand's measure / `reference` measure).
  # Measures: finger_width = median radius of the fingertip pads' collision geoms, span = thumb-tip to
  # index-tip (grasp_size_tips) at the zero pose, both rounded to 0.01 mm. `reference` is the Shadow's,
  # so its factors are exactly 1. null: the absolute tolerances above for every hand.
  tolerance_scaling:
    reference: {finger_width: 0.00705, span: 0.11672}   # m, the Shadow hand (conf/hand/shadow.yaml)
    scale: {tol_surface: finger_width, tol_penetration: finger_width, contact_slack: finger_width,
            squeeze: finger_width, tol_torque: span}
  verify:
    close_time: 0.3        # s, gravity off, actuators press
    hold_time: 2.0         # s, gravity on
    max_drift: 0.02        # m, object motion relative to the hand during the hold
    max_rotation: 0.6      # rad
    # six-direction disturbance test after the hold: s per direction (0 = off); a grasp is verified
    # when it holds all six; load null = the object's weight, or newtons
    disturb_time: 2.0
    disturb_load: null
    max_penetration: 0.01  # m, deepest start-state contact (hand-hand or hand-object); deeper = rejected (DexGraspBench's 1 cm)
    segment_steps: 250     # physics steps between the disturbance test's checks (an object past the bounds stops there)
    nthread: 2             # mujoco.rollout threads
    chunk: 64              # grasps per batched rollout
