# Shared settings of every chapter-5 sampler (tensorsyn/sampling/sampler.py). Condition keys:
# grasp_type = Gt, grasp_size = Gs, object_type = Ot, object_grasp_size = Os, posture = Gc,
# position = Gpos. The model files below only set `stages`.
_target_: tensorsyn.sampling.GraspSampler
rotation_head: vmf       # vmf | nn (Table 5.3)
latent_dim: 4
hidden: [64, 64]
epochs: 200
batch_size: 128
lr: 0.001
kl_weight: 0.05
# Test-time Gs, Os from the side size s (thesis 5.2.2): data = the training data's own median
# grasp_size - s and object_grasp_size - s per grasp type (this hand's tip distance relative to the
# side); thesis = the thesis' constants Gs = s - 0.5 cm, Os = s + 1.0 cm (its hand's); or a mapping
# {grasp_size: m, object_grasp_size: m}.
test_offsets: data
