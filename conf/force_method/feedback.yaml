# The tactile grasp-size controller with its release logic (thesis 4.2.3; tensorsyn/control/methods.py).
_target_: tensorsyn.control.methods.Feedback
release: true
