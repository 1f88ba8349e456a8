# Thesis 4.3.3 (1): pick and place with a tripod grasp (the spheres: a lateral tripod, another of the
# thesis' precision grasp types); run on every household prop.
defaults:                # the shared values (base.yaml), where the prop starts and where it goes (start/, ending/)
  - base
  - start: table
  - ending: place
  - _self_
_target_: tasks.force.ForceExperiment
name: pick_place
props: [paper_ball, plastic_cup, foam_brick, tennis_ball, bottle, apple, chips_can, juice_box, soup_can, mustard_bottle]
grasp_type: tripod
prop_grasp_types:        # the spheres: no tripod family within the training grasp sizes opens 8 mm past the 6 cm
                         # balls, and none squeezes the 4.5 cm paper ball opposed within 10 deg; the lateral tripod does
  paper_ball: lateral_tripod
  tennis_ball: lateral_tripod
  apple: lateral_tripod
