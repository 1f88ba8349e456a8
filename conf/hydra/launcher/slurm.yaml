# SLURM cluster sweeps: python launchers/<job>.py --multirun hydra/launcher=slurm ...
# (needs `pip install -e '.[cluster]'`); edit partition/time for your cluster on the command line.
defaults:
  - submitit_slurm

timeout_min: 240
cpus_per_task: 4
gpus_per_node: 0
mem_gb: 16
nodes: 1
tasks_per_node: 1
array_parallelism: 64
