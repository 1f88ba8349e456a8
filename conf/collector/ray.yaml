# Distributed collection through TorchRL's Ray backend (pip install ray; not installed here).
backend: ray
num_collectors: 16
options:
  ray_init_config: {address: auto}
  remote_configs: {num_cpus: 4, num_gpus: 0, memory: 8.0e9}
