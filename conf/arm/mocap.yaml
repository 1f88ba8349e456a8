# The force experiments' default wrist: a free body welded to a mocap target that plays the
# recorded waypoints (tasks/force.py; a mocap-rooted hand would have zero velocity, see issue 5).
kind: mocap
