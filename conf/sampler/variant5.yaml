# Table 5.4 variant 5: position | Gc, Gt, Ot; rotation | Gpos, Gc, Gt, Ot.
defaults: [model3]
stages:
  position: {condition: [posture, grasp_type, object_type]}
  rotation: {condition: [position, posture, grasp_type, object_type]}
