# Chapter 5: train a 6-DoF grasp sampler on the generated data and evaluate it in physics.
#   python launchers/sampler.py                                 # the cascade (Model 3, vMF head)
#   python launchers/sampler.py sampler=model1                  # Table 5.1 models: model1 | model2 | model3
#   python launchers/sampler.py sampler.rotation_head=nn        # Table 5.3
#   S=outputs/multirun/sampler/ch5                             # Tables 5.2, 5.3, 5.5 (11 runs)
#   python launchers/sampler.py -m sampler=model1,model2,model3,variant2,variant3,variant4,variant5,variant6,variant7 hydra.sweep.dir=$S
#   python launchers/sampler.py -m sampler=model3 sampler.rotation_head=nn hydra.sweep.dir=$S
#   python launchers/report.py report=sampler sweep_dir=$S
#   python launchers/sampler.py trained=$S/model3_vmf sampler.test_offsets=thesis   # re-evaluate, other offsets
#   Chapter 5 by the thesis' protocol, 3 training seeds (report: launchers/report.py report=thesis):
#   bash tests/benchmarks/chapter5_thesis.sh outputs/thesis/chapter5
# The data come from launchers/graspgen.py's folder for the same generation config (same rule:
# <shards_root>/n<per_cell>_seed<data_seed>_<hash>); if it has no merged dataset yet, the sampler says
# so and runs the generation first (resumable shards, shared by every job of a sweep).
defaults:
  - hand: shadow
  - data: default           # the grasps of the posture prior (data.path=...; null: the bundled dataset)
  - objects: thesis
  - physics: grasp
  - generation: chapter5
  - sizes: chapter5         # the sizes of each scale, shards_root
  - sampler: model3
  - logger: csv
  - scale: default          # default | medium | paper (conf/scale): picks the sizes
  - override hydra/output: tensorsyn
  - _self_

seed: 0                  # training seed: the sampler's init and batches, and the heuristic's posture prior
data_seed: 0             # the generation's seed (shared by all sampler runs)
eval_seed: ${data_seed}  # the evaluation draws (same for every model and training seed: paired with the heuristic)
also_offsets: [thesis]   # offset rules evaluated beside sampler.test_offsets on the same draws (data | thesis)
data_dir: null           # generated data folder; null = the one graspgen uses for this generation config
eval_per_cell: ${sizes.${scale}.eval_per_cell}   # sampled grasps per object and grasp type
trained: null            # a sampler run dir: evaluate its sampler.pt (with this config's sampler.test_offsets) instead of training
figure_object: box_medium
progress: true

hydra:
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}_${hydra:runtime.choices.sampler}_${sampler.rotation_head}
  sweep:
    subdir: ${hydra:runtime.choices.sampler}_${sampler.rotation_head}_seed${seed}
