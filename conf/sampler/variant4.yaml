# Table 5.4 variant 4: position | Gc, Gt, Ot, Os; rotation | Gpos, Gc, Gt, Ot, Os.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_type, object_type, object_grasp_size]}
  rotation: {condition: [position, posture, grasp_type, object_type, object_grasp_size]}
