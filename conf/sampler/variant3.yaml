# Table 5.4 variant 3: position | Gc, Gt, Gs, Ot; rotation | Gpos, Gc, Gt, Ot, Os.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_type, grasp_size, object_type]}
  rotation: {condition: [position, posture, grasp_type, object_type, object_grasp_size]}
