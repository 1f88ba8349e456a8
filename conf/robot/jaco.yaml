# Kinova Jaco (dm_control.entities.manipulators.kinova, 6 DoF) with the hand at its wrist: our
# stand-in for the thesis' Kinova Gen3 (7 DoF). The palm is under operational space control
# (tensorsyn/sim/osc.py) through the Jaco's velocity actuators. The base stands on the floor beside
# the table. Chapter 4 uses the same entry (conf/force.yaml robot_base_offset places its base).
_target_: tasks.arm.JacoRobot
_partial_: true
base_pos: [0.0, 0.25, 0.0]
hand_pos: [0.0, 0.0, 0.0]       # hand mount in the Jaco wrist-site frame
hand_quat: [1.0, 0.0, 0.0, 0.0]
ik_seed: [0.07, 1.39, 2.01, 0.87, 1.96, -1.6]   # arm joints the start-pose IK begins from
osc:
  gain: 10.0                    # 1/s: pose error -> end-effector velocity
  null_gain: 1.0                # 1/s: pull towards the start posture in the null space
  damping: 1.0e-3
  max_lead: 0.05                # m
  max_lead_rot: 0.5             # rad
