# Hold a grasped prop (tasks/hold.py) as a composer environment: instantiate(cfg.task) gives a
# dm_control composer.Environment; tasks.torchrl_env.make_torchrl_env turns it into a TorchRL env.
# Needs the hand, objects and physics groups in the primary config.
_target_: dm_control.composer.Environment
time_limit: 5.0                       # s; reaching it truncates (discount 1)
strip_singleton_obs_buffer_dim: true
recompile_mjcf_every_episode: false   # the MJCF does not change between episodes
random_state: null                    # seed through the TorchRL env's set_seed
task:
  _target_: tasks.hold.HoldTask
  hand: ${hand}
  physics: ${physics}
  objects: ${objects}
  obj: box_small                      # a name in the objects group
  mount: fixed                        # fixed | mocap | slides
  n_substeps: 10                      # physics steps per action: 50 Hz control at dt 0.002
  fall_distance: 0.05                 # m below the start height: terminate (discount 0)
  position_noise: 0.001               # m, uniform per axis, on the object's start position
  condim: 4
  # Default grasp: a palmar pinch of box_small (thumb pad against index pad, squeezing 2 mm on
  # each side), found by search over the hand's kinematics and checked to hold in MuJoCo.
  # Set posture / object_pos / object_quat together when changing the object.
  posture: {robot0:FFJ3: -0.224, robot0:FFJ2: 1.492, robot0:FFJ1: 0.15,
            robot0:MFJ3: -0.095, robot0:MFJ2: 0.3, robot0:MFJ1: 0.2,
            robot0:RFJ2: 0.3, robot0:RFJ1: 0.2, robot0:LFJ2: 0.3, robot0:LFJ1: 0.2,
            robot0:THJ4: 0.446, robot0:THJ3: 1.045, robot0:THJ2: 0.079, robot0:THJ1: 0.488, robot0:THJ0: -0.315}
  object_pos: [0.0396, -0.0702, 0.3699]         # m, hand frame; null: between thumb and index tips
  object_quat: [-0.4666, -0.0796, 0.8799, 0.0422]  # box x axis along the thumb-index opposition
