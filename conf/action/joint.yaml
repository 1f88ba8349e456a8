# The baseline hand action space: one action per joint neither coupled nor held (the hand's fixed_joints,
# the wrist, which the arm owns for every head: conf/tog.yaml task.task), mapped onto its limits.
# The experiment calls the partial with the hand (tensorsyn/rl/action_space.py JointActionHead).
_target_: tensorsyn.rl.action_space.JointActionHead
_partial_: true
