# Regrasp from a dataset grasp (tasks/regrasp.py) as a composer environment: each action is the next
# waypoint's actuator targets, ramped over regrasp.protocol.steps_per_waypoint physics steps.
# instantiate(cfg.task) gives a dm_control composer.Environment; tasks.torchrl_env.make_torchrl_env
# turns it into a TorchRL env. Needs the hand, objects and physics groups in the primary config.
_target_: dm_control.composer.Environment
time_limit: 2.0                       # s: 10 waypoints x 0.1 s + 1 s hold at the goal
strip_singleton_obs_buffer_dim: true
recompile_mjcf_every_episode: false
random_state: null                    # seed through the TorchRL env's set_seed
task:
  _target_: tasks.regrasp.dataset_regrasp_task
  hand: ${hand}
  objects: ${objects}
  physics: ${physics}
  obj: box_large                      # round-robin over every type there: conf/grasp_set/thesis_round_robin.yaml
  side: x
  n_grasps: 16
  grasp_index: 0                      # which of them the episode starts in
  dataset: null                       # null = the bundled dataset
  fall_distance: 0.05                 # m below the settled height: terminate (discount 0)
  protocol:                           # timing, thresholds, perturbations: tensorsyn/regrasp/protocol.py
    _target_: tensorsyn.regrasp.RegraspConfig   # (its defaults are conf/regrasp.yaml's)
    steps_per_waypoint: 50            # physics steps per action: 0.1 s per waypoint at dt 0.002
