# Kinova Jaco (dm_control.entities.manipulators.kinova, 6 DoF) with the hand at its wrist: our
# stand-in for the thesis' Kinova Gen3 (7 DoF). The palm is under operational space control
# (tensorsyn/sim/osc.py) through the Jaco's velocity actuators; the 6-DoF palm action turns its orientation
# target (task.task.rotation; the action heads hold the hand's wrist), which also follows the hand's
# own wrist joints. Chapter 4 uses the same entry (conf/force.yaml robot_base_offsets places its base).
_target_: tasks.arm.JacoRobot
_partial_: true
base_pos: [0.1, 0.3, 0.3]         # on a pedestal level with the table top, 10 cm before its edge, on the side
                                # of the hand's forearm (the Shadow mount is 29 cm behind the palm)
hand_pos: [0.0, 0.0, 0.0]       # hand mount in the Jaco wrist-site frame
hand_quat: [1.0, 0.0, 0.0, 0.0]
ik_seeds:                       # arm joints the start-pose IK begins from, in turn, until its solution clears the table
  - [0.07, 1.39, 2.01, 0.87, 1.96, -1.6]        # chapter 4's wrist poses
  - [-3.01, 4.13, 2.43, -2.27, 2.1, -0.59]      # elbow up over the TOG table (the first one's solution is inside it)
  - [0.1, 2.15, 4.22, -0.84, -2.04, -1.96]
osc:
  gain: 10.0                    # 1/s: pose error -> end-effector velocity
  null_gain: 1.0                # 1/s: pull towards the start posture in the null space
  damping: 1.0e-3
  max_lead: 0.05                # m
  max_lead_rot: 0.5             # rad
