# A group shared by force, graspgen, regrasp, sampler and synergy (one option, kept out of their primaries).
# The grasps a run reads (tensorsyn.data.load_dataset_config):
#   data.path=outputs/datagen/<run>/dataset   a dataset dir written by launchers/datagen.py
#   data.path=my_grasps.csv                   a CSV or NPZ grasp file (schema: tensorsyn/data/loaders.py)
path: null               # null: the dataset bundled with tensorsyn for this hand
angle_unit: rad          # rad | deg: the unit of the joint angles in a CSV/NPZ file
clip: false              # true: clip angles outside the joint limits (with a warning) instead of failing
verified_only: true      # keep only the grasps that held in physics, where the dataset marks them
