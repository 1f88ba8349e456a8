# Table 5.1 Model 1: one cVAE for the whole grasp, P(Gc, Gpos, Grot | Gt, Gs, Ot, Os).
defaults: [base]
stages:
  grasp: {targets: [posture, position, rotation], condition: [grasp_type, grasp_size, object_type, object_grasp_size]}
