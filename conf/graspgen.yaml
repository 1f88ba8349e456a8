# Chapter 5 data generation: heuristic grasps executed in MuJoCo, stored as resumable shards.
#   python launchers/graspgen.py                                   # small (2-6 min on 2 cores)
#   python launchers/graspgen.py scale=paper                       # 270,000 evaluations
#   python launchers/graspgen.py -m scale=paper out_dir=outputs/graspgen/paper num_shards=4 \
#       'shard_index=range(4)' hydra/launcher=local_pool generation.execution.nthread=1   # shards over jobs
#   python launchers/graspgen.py scale=paper out_dir=outputs/graspgen/paper merge_only=true
# A killed run resumes from its completed shards: rerun the same command. The shards live in
# <shards_root>/n<per_cell>_seed<seed>_<hash of the generation config>, the folder launchers/sampler.py
# looks in for the same generation config (tensorsyn.sampling.generation.generation_dir).
defaults:
  - hand: shadow
  - data: default           # the grasps of the posture prior (data.path=...; null: the bundled dataset)
  - objects: thesis
  - physics: grasp
  - generation: chapter5
  - sizes: chapter5         # the sizes of each scale, shards_root
  - logger: csv
  - scale: default          # default | medium | paper (conf/scale): picks the sizes
  - override hydra/output: tensorsyn
  - _self_

seed: 0
out_dir: null            # shard folder; null = the folder of this generation config below shards_root
shard_index: 0           # this job does shards k with k % num_shards == shard_index
num_shards: 1
merge: true              # merge all completed shards into <out_dir>/dataset at the end (num_shards=1 only)
merge_only: false
figure_object: box_medium  # Figure 5.6: generated grasp poses around this object
progress: true
