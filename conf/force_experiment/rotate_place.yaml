# Thesis 4.3.3 (2): pick a chips can, rotate it 90 degrees about the grasp axis, place it on a box.
defaults:                # the shared values (base.yaml), where the prop starts and where it goes (start/, ending/)
  - base
  - start: table
  - ending: place
  - _self_
_target_: tasks.force.ForceExperiment
name: rotate_place
props: [chips_can]
grasp_type: tripod
rotation: grasp_axis
rotation_deg: 90.0
ending:
  support_height: 0.12         # a taller support than the pick pedestal (the "box")
durations: {transport: 3.0}    # s for the carry with the turn (others: 1.5): turned in 1.5 s, the Jaco's joints would need
                               # up to 1.7 times their speed limits from the best base found (docs/simulation.md, "The Jaco through the turns")
