# What every experiment of conf/force_experiment/ shares (each lists `- base` first in its defaults and
# overrides single entries, e.g. `durations: {transport: 3.0}`); not an experiment by itself (no name, props,
# start or ending). Durations in seconds, lengths in metres, masses in kg (tasks/force/experiment.py).
_target_: tasks.force.ForceExperiment
grasp_type: tripod
prop_grasp_types: {}         # prop -> grasp type where it differs from grasp_type
rotation: none               # none | grasp_axis | vertical: the turn during the carry
rotation_deg: 0.0
place_offset: [0.0, 0.15, 0.0]   # from the pick to the place point (a table start carries it there)
retreat_height: 0.08
backoff: 0.02                # m the hand backs away from fingertips still touching the released prop, before the retreat,
backoff_force: 0.05          # N: ... when they still push with more than this (net); otherwise straight up
coins: 0                     # start in the air (start: person): additions of coins poured in, one per durations.coin s
coin_mass: 0.02              # kg per addition
squeeze: null                # m: the latent's pads must close this far below the prop's width (null: runner.squeeze);
                             # a heavier load needs more (the coins: the grip is ~6 mm of aperture per newton)
touch_only_grasp_fingers: true   # the prop collides with the grasp fingertips only (tasks/force/task.py ForceTask)
# s per phase. close 5 s: the stable loop gain (conf/force.yaml controller.K) closes the free hand at ~2 mm/s,
# and g_max is ~5-10 mm of aperture from contact; lift: 6 s for 8 cm (1.3 cm/s): at 3.2 cm/s the
# fingertips slid up the props before the 50 Hz loop built grip (docs/simulation.md)
durations:
  close: 5.0
  lift: 6.0
  transport: 1.5
  hold: 0.5
  place: 2.0
  handover: 2.5
  open: 0.5
  retreat: 0.8
  backoff: 0.5
  let_go: 1.0
  coin: 0.8                  # one addition of coins: poured in over `pour`, then still
  pour: 0.5
