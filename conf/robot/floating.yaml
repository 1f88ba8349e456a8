# The hand on a 6-DoF floating base: a free joint welded to a mocap body that the end-effector
# displacement moves. Same action and reward as the Jaco; the CPU default (faster, no arm dynamics).
# The task calls the partial with its arena and the hand (tasks/arm.py FloatingRobot).
_target_: tasks.arm.FloatingRobot
_partial_: true
weld_solref: [0.02, 1.0]
max_lead: 0.05                  # m the base target may run ahead of the hand
max_lead_rot: 0.5               # rad the base target may turn ahead of the hand (a further turn is not taken)
