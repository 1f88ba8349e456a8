# No force feedback at the tightest grasp size the controller may command (g_min).
_target_: tensorsyn.control.methods.TightOpenLoop
