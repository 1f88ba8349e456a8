# TorchRL Collector in this process (the CPU default). train() gives the env factory, the policy
# and the frame counts.
_target_: torchrl.collectors.Collector
_partial_: true
backend: direct
