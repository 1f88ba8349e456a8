# The force experiments' world (tasks/force/task.py ForceTask): the hand on a wrist that follows the
# recorded waypoints, one prop on its support, a simulated person. A partial: the runner
# (tensorsyn/control/experiment.py) completes it with each experiment and prop.
defaults:
  - sensor: fts3
  - person: push_up
  - _self_
_target_: tasks.force.ForceTask
_partial_: true
_convert_: all
hand: ${hand}
physics: ${physics}
wrist:                    # what carries the hand along the waypoints (tasks/force/wrist.py)
  _target_: tasks.force.wrist.mount
  _partial_: true           # a fresh one per task: an arm's wrist holds its robot and tracking error
  robot: ${oc.select:robot,null}     # null: WeldedWrist, the free wrist welded to the mocap target; robot=jaco: ArmWrist
  base_offsets: ${robot_base_offsets}
control_timestep: 0.02    # s: the FTS-3 sensors' 50 Hz (physics at physics.timestep)
condim: 4                 # hand-prop contacts: sliding + torsional friction (a fingertip pad has a contact patch);
                          # condim 3 (no torsion) lets two-finger holds spin about the contact line (cup dropped at let-go)
support_margin: 0.01      # m: the pick and place supports reach this far beyond the prop's largest half-size
friction_jitter: 0.2      # the prop's sliding friction x U(0.8, 1.2) per episode (seeded): 5 seeds = 5 frictions
