# Ten household-like props for the force experiments (thesis 4.3.1: 1 g to 380 g), built from
# primitives. Masses are the real objects'; shapes are scaled to the dataset objects'
# proportions (conf/objects/thesis.yaml: up to 6 cm wide, 8 cm long), because each prop starts
# from a recorded dataset grasp of a same-shape object (tensorsyn/control/calibration.py) and a
# longer prop would run into the palm. Friction is the prop's own: the force task gives props
# contact priority, so it is not MuJoCo's max(hand 1.0, prop).
_target_: tensorsyn.objects.ObjectSet
objects:
  paper_ball:     {shape: sphere,   size: [0.0225],              mass: 0.001, friction: [0.8, 0.01, 0.0001], rgba: [0.95, 0.95, 0.9, 1], in_dataset: false}
  plastic_cup:    {shape: cylinder, size: [0.02, 0.035],         mass: 0.008, friction: [0.6, 0.01, 0.0001], rgba: [0.9, 0.3, 0.3, 1], sides: [radial], in_dataset: false}
  foam_brick:     {shape: box,      size: [0.0125, 0.02, 0.03],  mass: 0.015, friction: [1.2, 0.01, 0.0001], rgba: [0.6, 0.35, 0.2, 1], sides: [x], in_dataset: false}
  tennis_ball:    {shape: sphere,   size: [0.03],                mass: 0.057, friction: [1.0, 0.01, 0.0001], rgba: [0.8, 0.9, 0.2, 1], in_dataset: false}
  bottle:         {shape: cylinder, size: [0.02, 0.04],          mass: 0.12,  friction: [0.7, 0.01, 0.0001], rgba: [0.3, 0.6, 0.9, 1], sides: [radial], in_dataset: false}
  apple:          {shape: sphere,   size: [0.03],                mass: 0.18,  friction: [0.9, 0.01, 0.0001], rgba: [0.8, 0.1, 0.1, 1], in_dataset: false}
  chips_can:      {shape: cylinder, size: [0.02, 0.04],          mass: 0.19,  friction: [0.8, 0.01, 0.0001], rgba: [0.9, 0.2, 0.1, 1], sides: [radial], in_dataset: false}
  juice_box:      {shape: box,      size: [0.015, 0.025, 0.04],  mass: 0.25,  friction: [0.8, 0.01, 0.0001], rgba: [0.9, 0.6, 0.1, 1], sides: [x], in_dataset: false}
  soup_can:       {shape: cylinder, size: [0.02, 0.03],          mass: 0.30,  friction: [0.7, 0.01, 0.0001], rgba: [0.7, 0.7, 0.75, 1], sides: [radial], in_dataset: false}
  mustard_bottle: {shape: box,      size: [0.015, 0.025, 0.04],  mass: 0.38,  friction: [0.8, 0.01, 0.0001], rgba: [0.95, 0.8, 0.1, 1], sides: [x], in_dataset: false}
