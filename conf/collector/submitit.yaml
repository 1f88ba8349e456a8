# Distributed collection on SLURM through TorchRL's submitit backend.
backend: submitit
num_collectors: 16
options:
  slurm_kwargs: {timeout_min: 600, slurm_partition: cpu, cpus_per_task: 8}
