# Table 5.1 Model 2: P(Gc | Gt, Gs, Ot, Os) and P(Gpos, Grot | Gt, Gs, Ot, Os).
defaults: [base]
stages:
  posture: {targets: [posture], condition: [grasp_type, grasp_size, object_type, object_grasp_size]}
  pose: {targets: [position, rotation], condition: [grasp_type, grasp_size, object_type, object_grasp_size]}
