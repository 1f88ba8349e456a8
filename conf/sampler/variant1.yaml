# Table 5.4 variant 1: position | Gc, Gt, Gs, Ot, Os; rotation | Gpos, Gc, Gt, Gs, Ot, Os.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_type, grasp_size, object_type, object_grasp_size]}
  rotation: {condition: [position, posture, grasp_type, grasp_size, object_type, object_grasp_size]}
