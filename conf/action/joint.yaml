# The baseline hand action space: one action per uncoupled joint, mapped onto its limits.
# The experiment calls the partial with the hand (tensorsyn/rl/action_space.py JointActionHead).
_target_: tensorsyn.rl.action_space.JointActionHead
_partial_: true
