# Thesis 4.3.3 (1): pick and place with a tripod grasp; run on every household prop.
_target_: tasks.force.ForceExperiment
name: pick_place
props: [paper_ball, plastic_cup, foam_brick, tennis_ball, bottle, apple, chips_can, juice_box, soup_can, mustard_bottle]
grasp_type: tripod
ending: place
