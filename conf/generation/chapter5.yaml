# A group shared by graspgen and sampler (one option, kept out of their primaries).
# Chapter-5 data generation (tensorsyn/sampling/generation.py): prior cVAE postures for the six
# precision types, the opposition heuristic, close / shake / hold in MuJoCo. Sizes come from the
# primary config's `scale` (default | medium | paper).
_target_: tensorsyn.sampling.generation.GenerationConfig
grasp_types: [tripod, palmar_pinch, parallel_extension, writing_tripod, lateral_tripod, tip_pinch]
objects: null            # null = the 9 dataset objects of `objects` (3 spheres, 3 boxes, 3 cylinders)
per_cell: ${sizes.${scale}.per_cell}
shard_size: ${sizes.${scale}.shard_size}
prior:                   # the initial cVAE (posture | grasp type), used only here
  latent_dim: 3
  hidden: [64, 64]
  epochs: 300
  batch_size: 64
  lr: 0.001
  kl_weight: 0.05
heuristic:               # the object's faces at the opposition points on the posture's closing path
  squeeze: 0.005         # m, the command closes on to side width - squeeze (thesis 5.2.2: g_s = s - 0.5 cm)
  clearance: 0.005       # m, the open start is at least this much wider than the side
  max_draws: 10          # prior batches per shard to find postures that fit the object (then: closest side)
  path: [0.3, 1.6]       # closing path = joint angles scaled by lam in this range
  path_points: 66
  max_overlap: 0.002     # m, placements whose open start lies deeper inside the object are redrawn (collision check)
  spin: random           # spin about the aligned axis: random (uniform; the thesis does not say) | palm (deterministic variant)
execution:
  close_time: 0.5        # s, gravity off, finger targets ramp closed
  shake_time: 1.0        # s, gravity off: forward-back, then left-right
  shake_amplitude: 0.015 # m
  shake_frequency: 3.0   # Hz
  hold_time: 5.0         # s, gravity on (thesis: held 5 s)
  open_fraction: 0.3     # the fingers start 30% opened
  max_drift: 0.03        # m of object motion relative to the hand = dropped
  timestep: 0.006        # s; 99.3% agreement with dt 0.002, full length (docs/simulation.md; tests/benchmarks/test_graspgen_bench.py)
  segment_time: 0.5      # s between early-termination checks (dropped objects leave the batch)
  early_stop: true
  nthread: 2
  chunk: 128
