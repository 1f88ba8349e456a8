# @package _global_
# A group shared by regrasp, report and synergy (one option, kept out of their primaries).
# Latent smoothness grids of thesis 3.1.1 (N x N points over the encoded dataset's box), the one
# place for them: synergy training, the regrasp experiment and both reports read `smoothness_grids`.
smoothness_grids: [5, 15, 25]
evaluation:
  # Which posture entries reconstruction error and smoothness are taken over:
  #   independent: the hand's joints that are neither `fixed_joints` nor `coupled` (HandSpec.independent_joints;
  #                Shadow: 18 of 24, the 2 wrist joints and the 4 J0 joints left out), the thesis' joint space
  #   all:         the whole posture vector (every fixed and coupled entry counted), the kept variant
  joints: independent
