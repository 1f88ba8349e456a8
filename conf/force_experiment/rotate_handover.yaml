# Thesis 4.3.3 (3): as rotate_place, then a simulated person takes the can from below, pushing up.
_target_: tasks.force.ForceExperiment
name: rotate_handover
props: [chips_can]
grasp_type: tripod
rotation: grasp_axis
rotation_deg: 90.0
ending: handover
