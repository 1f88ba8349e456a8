# Distributed collection through TorchRL's Ray backend (pip install ray, or the project's [cluster] extra).
_target_: torchrl.collectors.Collector
_partial_: true
backend: ray
num_collectors: 16
backend_options:
  ray_init_config: {address: auto}
  remote_configs: {num_cpus: 4, num_gpus: 0, memory: 8.0e9}
