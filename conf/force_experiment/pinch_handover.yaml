# Thesis 4.3.3 (4): pinch a foam brick (thumb and index only), turn it 180 degrees about the
# vertical (it stays below the palm, so a person can take it from below), hand it over.
defaults:                # the shared values (base.yaml), where the prop starts and where it goes (start/, ending/)
  - base
  - start: table
  - ending: handover
  - _self_
_target_: tasks.force.ForceExperiment
name: pinch_handover
props: [foam_brick]
grasp_type: palmar_pinch
rotation: vertical
rotation_deg: 180.0
durations: {transport: 3.0}    # s for the carry with the turn (others: 1.5): turned in 1.5 s, the Jaco's joints would need
                               # up to 1.7 times their speed limits from the best base found (docs/simulation.md, "The Jaco through the turns")
