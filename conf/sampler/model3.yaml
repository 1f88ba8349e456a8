# Table 5.1 Model 3, the cascade (thesis 5.1.2): posture | Gt, Gs, Ot; position | Gc, Gt, Gs, Ot, Os;
# rotation | Gpos, Gc, Gt, Gs, Ot, Os. Identical to Table 5.4's variant 1.
defaults: [base]
stages:
  posture: {targets: [posture], condition: [grasp_type, grasp_size, object_type]}
  position: {targets: [position], condition: [posture, grasp_type, grasp_size, object_type, object_grasp_size]}
  rotation: {targets: [rotation], condition: [position, posture, grasp_type, grasp_size, object_type, object_grasp_size]}
