# TorchRL Collector in this process (the CPU default).
backend: direct
num_collectors: 1
options: null
