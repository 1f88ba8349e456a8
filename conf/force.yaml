# Chapter 4: the tactile grasp-size controller on conditional synergies, in the five experiments
# of section 4.3.3, against open-loop and no-release baselines.
#   python launchers/force.py                                  # all experiments, all methods
#   python launchers/force.py smoke=true                       # one prop, ~15 s
#   python launchers/force.py synergy_run=outputs/synergy/<run> # reuse a trained cVAE
#   python launchers/force.py robot=jaco                        # the hand at the Kinova Jaco's wrist
defaults:
  - hand: shadow
  - data: default
  - physics: grasp
  - objects@props: household
  - controller: grasp_size
  - force_policy@policy: synergy
  - force_task@task: default
  - robot: null           # null: welded free wrist on the waypoints | jaco: the Kinova Jaco's end effector follows them
  - model: cvae
  - force_experiment@experiments.pick_place: pick_place
  - force_experiment@experiments.rotate_place: rotate_place
  - force_experiment@experiments.rotate_handover: rotate_handover
  - force_experiment@experiments.pinch_handover: pinch_handover
  - force_experiment@experiments.coins: coins
  - force_experiment@experiments.mass_growth: mass_growth
  - force_method@runner.strategies.feedback: feedback        # the methods runner.methods may name (conf/force_method/);
  - force_method@runner.strategies.no_release: no_release    # a new one: +force_method@runner.strategies.<name>=<yaml>
  - force_method@runner.strategies.open_loop: open_loop
  - force_method@runner.strategies.open_loop_tight: open_loop_tight
  - logger: csv
  - override hydra/output: tensorsyn
  - _self_

model:
  condition_keys: [grasp_type, grasp_size]   # the controller's decoder (thesis 4.3.1)
  standardize_condition: true   # grasp_size (m, sd ~1 cm) enters the networks z-scored: in raw metres the decoder
                                # moved the pads 0.09-0.2 mm per mm of condition (the data: 0.95), docs/simulation.md
seed: 0
robot_base_offsets:       # robot=jaco: where the base may stand, from the start wrist pose: [along the fingers' horizontal
                          # direction, to their left, height] (m), tried in turn per episode; the first from which the arm
                          # reaches the start pose and follows the waypoints within its joint speed limits is used, and an
                          # episode with none is an invalid row (tasks/force/wrist.py); null: conf/robot/jaco.yaml base_pos
  - [-0.2, 0.4, 0.2]      # the pick-and-place and coins episodes (seeds 0-4)
  - [-0.1, 0.2, 0.3]      # the rotate experiments' seeds 1-4
  - [-0.3, 0.4, 0.0]      # their seed 0; no base among 30 tried passes the pinch's 180-degree turn
synergy_run: null         # run dir of a trained cVAE (launchers/synergy.py); null = train one here
only: null                # a list of experiment names to run; null = all
only_props: null          # a list of props each experiment is restricted to; null = the experiments' own lists
smoke: false              # true: pick_place with smoke_prop, feedback and open loop
smoke_prop: bottle

runner:                   # tensorsyn/control/experiment.py
  _target_: tensorsyn.control.ForceExperimentRunner
  task: ${task}
  policy: ${policy}
  controller: ${controller}
  methods: [feedback, no_release, open_loop, open_loop_tight]   # run in turn, by their names in runner.strategies (above)
  seeds: ["${seed}"]         # episode seeds (latent sample, sensor noise); the full report: seeds=[0,1,2,3,4]
  latent: prior           # prior: one N(0, I) sample per grasp (thesis 4.2.3); dataset: the posterior mean of the recorded grasp
  candidates: 1           # latent=prior: 1 = the thesis' one prior sample per episode (4.2.3), run even where the tests below
                          # reject it (latent_admissible: false in its row); one whose pads cannot open past the prop is a failed
                          # episode (grasp_failure), counted; > 1 (the kept variant: 256) = seeded samples tried in turn, the
                          # first admissible one used (rejection sampling from the prior restricted to families that grasp)
  clearance: 0.008        # m: the family's pads must open this far beyond the prop's width; the hand starts there (g_max)
  squeeze: 0.005          # m: ... and close this far below it (grip to build after contact)
  min_facing: 0.5         # cosine: ... and where they span the prop, the pads face each other (60 deg at most)
  max_misalignment: 10.0  # deg: ... and on the prop seated for it, the thumb's contact normal opposes the fingers' (task.squeeze_misalignment):
                          # at 24 deg the chips can's tripod squeeze read f_t = 0.5-0.9 of f_n on the support (docs/simulation.md)
  squeeze_range: 0.05     # m: g_min = contact aperture - this (or the family's smallest aperture)
  released_force: 0.01    # N: filtered normal force below which the object counts as released
  released_steps: 5
  release_timeout: 3.0    # s: give up releasing and retreat
  max_release_speed: 0.1  # m/s: faster just after the last contact = thrown, not a success
  drop_slip: 0.02         # m of slip in the hand that counts as a drop
  place_tolerance: 0.015  # m from the placing target where the hand lets go; at the end the prop still rests at its height
  handover_tolerance: 0.03
  pre_contact_tolerance: 0.005  # m the prop may move before the first hand contact; more: the episode is invalid (set-up)
  touch_force: 0.05      # N: a grasp fingertip pressing harder touches the prop (close_tips, lift_tips in results.json)
  plots: true
