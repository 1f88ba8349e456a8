# @package task
# The TOG env factory (conf/tog.yaml `task`; the package: see conf/env/batched.yaml).
# One dm-control composer environment per world (tasks/tog.py make_tog_env) in a TorchRL SerialEnv.
_target_: tasks.tog.make_tog_envs
