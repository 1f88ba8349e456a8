# Chapter 4: the tactile grasp-size controller on conditional synergies, in the five experiments
# of section 4.3.3, against open-loop and no-release baselines.
#   python launchers/force.py                                  # all experiments, all methods
#   python launchers/force.py smoke=true                       # one prop, ~1 minute
#   python launchers/force.py synergy_run=outputs/synergy/<run> # reuse a trained cVAE
defaults:
  - hand: shadow
  - data: default
  - physics: grasp
  - objects@props: household
  - controller: grasp_size
  - robot: null           # null: welded free wrist on the waypoints | jaco: the Kinova Jaco's end effector follows them
  - model: cvae
  - task@experiments.pick_place: force_pick_place
  - task@experiments.rotate_place: force_rotate_place
  - task@experiments.rotate_handover: force_rotate_handover
  - task@experiments.pinch_handover: force_pinch_handover
  - task@experiments.coins: force_coins
  - logger: csv
  - _self_

model:
  condition_keys: [grasp_type, grasp_size]   # the controller's decoder (thesis 4.3.1)
seed: 0
robot_base_offset: [-0.44, 0.27, 0.0]   # robot=jaco: the base this far along the fingers' horizontal direction, to their left,
                          # and height, from the start wrist pose (tasks/force.py); null: conf/robot/jaco.yaml base_pos
synergy_run: null         # run dir of a trained cVAE (launchers/synergy.py); null = train one here
methods: [feedback, no_release, open_loop]
aperture: true            # grasp size = decoded fingertip aperture (m), see tensorsyn/control/policy.py
latent: dataset           # dataset: posterior mean of the recorded (verified) grasp; prior: one N(0, I) sample per episode (thesis).
                          # dataset by default: prior samples gave postures that missed the props with the distal pads (issue 5 notes)
only: null                # a list of experiment names to run; null = all
smoke: false              # true: pick_place with one prop, feedback and open loop
smoke_prop: bottle
sensor:
  noise_std: 0.002        # N per axis, Gaussian
  tips: [th, ff, mf, rf, lf]
  frame: contact          # pad | contact (tasks/sensors.py): z on the contact normal: the Shadow fingertips are capsules,
                          # a prop touched off the pad centre reads as tangential force in the fixed pad frame
condim: 4                 # hand-prop contacts: sliding + torsional friction (a fingertip pad has a contact patch);
                          # condim 3 (no torsion) lets two-finger holds spin about the contact line (cup dropped at let-go)
actuator_scale: 5.0       # finger servo kp and force range x this (tasks/force.py ForceTask._scale_actuators): the gymnasium
                          # Shadow model's kp = 1 N m/rad, +-0.9 N m give ~1 N at a fingertip; the thesis' hands exert several N
                          # and the 120-380 g props need ~2-3 N per tip at friction 0.7
control_timestep: 0.02    # s: the FTS-3 sensors' 50 Hz (physics at physics.timestep)
episode:
  open_margin: 0.005      # m of fingertip aperture: g_max = contact aperture + this (the open pre-grasp; the loop closes at ~5 mm/s)
  squeeze_range: 0.05     # m: g_min = contact aperture - this (or the family's smallest aperture)
  released_force: 0.01    # N: filtered normal force below which the object counts as released
  released_steps: 5
  release_timeout: 3.0    # s: give up releasing and retreat
  drop_slip: 0.02         # m of slip in the hand that counts as a drop
  place_tolerance: 0.015  # m from the placing target
  handover_tolerance: 0.03
plots: true

hydra:
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}
  job:
    chdir: false
