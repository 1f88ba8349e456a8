# Table 5.4 variant 6: position | Gc, Gs, Ot, Os; rotation | Gpos, Gc, Gs, Ot, Os.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_size, object_type, object_grasp_size]}
  rotation: {condition: [position, posture, grasp_size, object_type, object_grasp_size]}
