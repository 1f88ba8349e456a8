# The thesis' grasped objects (3.2.1): ball, box, cylinder in three sizes (the labelled subset used
# for training), plus a pen and a cube. Sizes follow MuJoCo geom conventions: sphere [radius],
# box [half x, half y, half z], cylinder [radius, half height]. Masses in kg: light, hollow
# plastic objects like those teleoperated in the thesis' datasets.
_target_: tensorsyn.objects.ObjectSet
objects:
  ball_small:      {shape: sphere,   size: [0.015],              size_label: small,  mass: 0.01}
  ball_medium:     {shape: sphere,   size: [0.0225],             size_label: medium, mass: 0.025}
  ball_large:      {shape: sphere,   size: [0.03],               size_label: large,  mass: 0.045}
  box_small:       {shape: box,      size: [0.01, 0.015, 0.02],  size_label: small,  mass: 0.01}
  box_medium:      {shape: box,      size: [0.0125, 0.02, 0.03], size_label: medium, mass: 0.02}
  box_large:       {shape: box,      size: [0.015, 0.025, 0.04], size_label: large,  mass: 0.04}
  cylinder_small:  {shape: cylinder, size: [0.01, 0.02],         size_label: small,  mass: 0.01}
  cylinder_medium: {shape: cylinder, size: [0.015, 0.03],        size_label: medium, mass: 0.02}
  cylinder_large:  {shape: cylinder, size: [0.02, 0.04],         size_label: large,  mass: 0.045}
  pen:             {shape: cylinder, size: [0.005, 0.07],        size_label: small,  mass: 0.01, sides: [radial], in_dataset: false}
  cube:            {shape: box,      size: [0.02, 0.02, 0.02],   size_label: medium, mass: 0.05, sides: [x], in_dataset: false}
