# @package _global_
# Latent smoothness grids of thesis 3.1.1 (N x N points over the encoded dataset's box), the one
# place for them: synergy training, the regrasp experiment and both reports read `smoothness_grids`.
smoothness_grids: [5, 15, 25]
