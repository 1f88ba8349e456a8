# The thesis' grasped objects (3.2.1): ball, box, cylinder in three sizes (the labelled subset used
# for training), plus a pen and a cube. Sizes follow MuJoCo geom conventions: sphere [radius],
# box [half x, half y, half z], cylinder [radius, half height]. Masses come from the volume and the
# material's density (kg/m^3; `interior: hollow` = a closed shell `wall` m thick), so each object
# weighs what a real object of its size and material weighs (table: docs/objects.md).
_target_: tensorsyn.objects.ObjectSet
objects:
  # solid rubber balls (natural rubber, ~1100 kg/m^3)
  ball_small:      {shape: sphere,   size: [0.015],              size_label: small,  density: 1100}
  ball_medium:     {shape: sphere,   size: [0.0225],             size_label: medium, density: 1100}
  ball_large:      {shape: sphere,   size: [0.03],               size_label: large,  density: 1100}
  # solid wooden blocks (beech, ~700 kg/m^3)
  box_small:       {shape: box,      size: [0.01, 0.015, 0.02],  size_label: small,  density: 700}
  box_medium:      {shape: box,      size: [0.0125, 0.02, 0.03], size_label: medium, density: 700}
  box_large:       {shape: box,      size: [0.015, 0.025, 0.04], size_label: large,  density: 700}
  # solid plastic rods (acrylic / PMMA, ~1180 kg/m^3)
  cylinder_small:  {shape: cylinder, size: [0.01, 0.02],         size_label: small,  density: 1180}
  cylinder_medium: {shape: cylinder, size: [0.015, 0.03],        size_label: medium, density: 1180}
  cylinder_large:  {shape: cylinder, size: [0.02, 0.04],         size_label: large,  density: 1180}
  # a ballpoint pen: hollow polystyrene barrel (~1050 kg/m^3), 1 mm wall
  pen:             {shape: cylinder, size: [0.005, 0.07],        size_label: small,  density: 1050, interior: hollow, wall: 0.001, sides: [radial], in_dataset: false}
  # a wooden toy cube (beech, ~700 kg/m^3)
  cube:            {shape: box,      size: [0.02, 0.02, 0.02],   size_label: medium, density: 700, sides: [x], in_dataset: false}
