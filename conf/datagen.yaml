# Generate (or load) the precision-grasp dataset and print its summary.
#   python launchers/datagen.py dataset.grasps_per_cell=3 seed=3
#   python launchers/datagen.py use_bundled=true         # just summarise the shipped dataset
defaults:
  - hand: shadow
  - objects: thesis
  - physics: grasp
  - dataset: precision
  - logger: csv
  - override hydra/output: tensorsyn
  - _self_

seed: 0
use_bundled: false     # load the dataset shipped in the package instead of generating
write_bundled: false   # also install the generated dataset as the package's bundled one
check_bundled: false   # regenerate and compare fingerprints with the bundled dataset
export_csv: null       # with use_bundled=true: also write its verified grasps to this CSV (the user-grasp format)
progress: true
shards_root: outputs/datagen/shards   # resumable checkpoints (IK batches, verification chunks), one folder per config
