# Precision-grasp synthesizer (tensorsyn/data/synthesizer.py): the hand's grasp types x objects x sides.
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
  iterations: 300
  squeeze_iterations: 120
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
  w_torque: 5000.0      # weight of the torque term in the IK energy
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
  nthread: 2
