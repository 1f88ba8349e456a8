# @package task
# One dm-control composer environment per world (tasks/tog.py make_tog_env) in a TorchRL SerialEnv.
_target_: tasks.tog.make_tog_envs
