# Worker processes, each with its own batch of environments (keep <= 2 on a shared 2-core machine).
_target_: torchrl.collectors.Collector
_partial_: true
backend: process
num_collectors: 2
