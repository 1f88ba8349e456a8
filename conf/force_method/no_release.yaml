# The same controller without the release logic: the hand opens only when the waypoints end.
_target_: tensorsyn.control.methods.Feedback
release: false
