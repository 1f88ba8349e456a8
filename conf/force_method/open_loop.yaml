# No force feedback: the dataset's grasp size (the recorded squeeze below the contact aperture).
_target_: tensorsyn.control.methods.OpenLoop
