# Distributed collection through TorchRL's Ray backend (tensorsyn/rl/collectors.py ray_collector; ray is
# in the project's [cluster] extra; docs/cluster.md: a head, workers, the auth token).
# No address: the launcher starts a local Ray cluster in its process;
#   python launchers/tog.py collector=ray collector.address=auto        # join a running cluster
_target_: tensorsyn.rl.collectors.ray_collector
_partial_: true
address: null                   # null: local cluster | auto | ray://<head>:10001
num_collectors: 2               # remote workers, each stepping train.n_envs environments
cpus_per_collector: 1
memory_per_collector: 2.0e9     # bytes
sync: true                      # true: each batch concatenates one rollout per worker
local_cpus: null                # CPUs of the local cluster (null: all of this machine)
worker_start_timeout_s: 600     # local cluster: how long Ray waits for a worker process to start (loaded machine)
