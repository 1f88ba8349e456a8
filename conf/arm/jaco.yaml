# The hand at the wrist of the Kinova Jaco (conf/robot/jaco.yaml, tasks/arm.py JacoRobot): the
# arm's operational space controller (tensorsyn/rl/osc.py) makes the wrist follow the recorded
# waypoints every physics step. The base stands behind the hand and to its side; the prop's resting
# pose sets the wrist's yaw, so the base is placed per episode (base_offset). With this seed the
# start-pose IK keeps every link above the floor (a base at (-0.5, 0, 0) put the elbow into it).
#   python launchers/force.py arm=jaco
defaults:
  - /robot/jaco@_here_
  - _self_
base_pos: [-0.8, 0.3, 0.0]      # used only with base_offset: null
base_offset: [-0.44, 0.27, 0.0] # m: base this far along the fingers' horizontal direction, to their left, and height, from the
                                # start wrist pose (tasks/force.py); (-0.44, 0.27) is where base_pos stands for the bottle's grasp
