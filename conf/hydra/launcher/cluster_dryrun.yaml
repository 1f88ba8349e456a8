# submitit's local executor: the SLURM code path on this machine, to dry-run a cluster sweep.
defaults:
  - submitit_local

timeout_min: 60
cpus_per_task: 1
gpus_per_node: 0
nodes: 1
tasks_per_node: 1
