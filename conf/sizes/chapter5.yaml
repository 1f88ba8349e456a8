# @package _global_
# A group shared by graspgen and sampler (one option, kept out of their primaries).
# Chapter-5 sizes, shared by launchers/graspgen.py and launchers/sampler.py: one row per `scale`, the
# experiment's size by name (conf/scale/; TOG's sizes per scale are conf/tog_sizes/): default = runs on
# 2 CPU cores in minutes, paper = the thesis' sizes; medium = a tenth of the thesis' data (about an hour
# of generation on 2 cores). `scale` is set by the scale group, last in the primary config's defaults.
sizes:
  default: {per_cell: 48, shard_size: 48, eval_per_cell: 12}     # 9 objects x 5 types x 48 = 2,160 evaluations; 540 sampled
  medium: {per_cell: 500, shard_size: 100, eval_per_cell: 40}    # 22,500 evaluations (5 sampleable types); 1,800 sampled
  paper: {per_cell: 5000, shard_size: 250, eval_per_cell: 500}   # thesis 5.2.1: 270,000 evaluations; 27,000 sampled
shards_root: outputs/graspgen/data   # generated data, one folder per generation config (generation_dir)
