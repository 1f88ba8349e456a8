# Distributed collection on SLURM through TorchRL's submitit backend.
_target_: torchrl.collectors.Collector
_partial_: true
backend: submitit
num_collectors: 16
backend_options:
  slurm_kwargs: {timeout_min: 600, slurm_partition: cpu, cpus_per_task: 8}
