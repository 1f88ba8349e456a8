# Parallel local sweeps over processes: python launchers/<job>.py --multirun hydra/launcher=local_pool ...
# (needs `pip install -e '.[cluster]'`); one job per core by default.
defaults:
  - joblib

n_jobs: 2
backend: loky
