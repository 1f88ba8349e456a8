# @package task
# The TOG env factory (conf/tog.yaml `task`, which launchers/tog.py instantiates): this group gives it its
# _target_ and that factory's own options. The package is the primary's node, kept as `task` so overrides
# such as task.task.observe_category and saved runs' configs keep their keys.
# The task's worlds stepped together in one TorchRL env (tasks/tog_batched.py): the composer task's
# model, reward and resets, without composer's per-world Python. Observations and rewards equal
# env=composer's for the same seeds and actions. The floating robot only (robot=jaco: env=composer).
_target_: tasks.tog_batched.make_batched_tog_env
nthread: 1                      # threads stepping the worlds' physics (the rest of a step holds the GIL); 1:
                                # collector=process already runs a worker per core (docs/cluster.md)
