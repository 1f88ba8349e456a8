# Table 5.4 variant 7: position | Gc, Gt, Gs, Os; rotation | Gpos, Gc, Gt, Gs, Os.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_type, grasp_size, object_grasp_size]}
  rotation: {condition: [position, posture, grasp_type, grasp_size, object_grasp_size]}
