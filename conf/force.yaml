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
  - force_task/sensor@task.sensor: fts3     # the world's parts with a choice (conf/force_task/)
  - force_task/person@task.person: push_up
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

# Tactile grasp-size controller (thesis 4.2, parameters 4.3.2). Forces in N, grasp size in m.
# f_offset, gain and the filter constants are the thesis' values (the units carry over).
# K does not carry over: the thesis' K = 100 is per unit of the RH8D's grasp-size variable, at
# its fingertip stiffness. Here K is metres of fingertip aperture per newton per 50 Hz sample, set
# for the simulated Shadow hand: the grip stiffness times K should stay below 1 for a stable loop
# with servo lag. At kp = 1 N m/rad the grip stiffness is about 100-300 N/m (K = 0.004); the hand's
# servos have kp = 5 (conf/hand/shadow.yaml `actuator`), so the grip is ~5x stiffer and
# K = 0.004 / 5 = 0.0008 keeps the same loop gain (K = 0.004 there oscillated: 0.037-0.061 m, kN spikes).
controller:
  _target_: tensorsyn.control.GraspSizeController
  _partial_: true           # n_tips, tips, g_min, g_max, release come from the runner (hand, grasp type, prop, method)
  f_offset: 0.05            # N, thesis: 50 mN (the empty plastic cup is not crushed)
  gain: 2.0                 # G of eq. 4.1, thesis 2.0; the thesis-protocol sweep runs G = 0.5, 1, 2, 3, 4 (docs/usage/chapter4.md)
  K: 0.0008                 # m/N per sample (see above)
  width: 0.1                # N, w_thr: width of the dead band (not given in the thesis)
  alpha_tangential: 0.7     # thesis 4.3.2
  alpha_normal: 0.5         # thesis 4.3.2
  release: true             # false: the no-release baseline
  release_test: tangential  # 4.2.2: tangential (the thesis: the angle of the net world tangential fingertip force with
                            # gravity > 90 deg) | net (a kept departure: the net fingertip force, normal components included,
                            # armed after arm_samples samples of load along gravity above release_min_force)
  release_min_force: 0.03   # N, release_test=net only: net force below which its direction is not trusted (sensor noise)
  gravity: [0.0, 0.0, -9.81]
  on_fault: error           # error | hold (freeze the grasp size and state on a NaN reading)
  tangential: sum           # f_t of eq. 4.1: sum | mean. sum = |world vector sum of the grasp fingertips' tangential forces|:
                            # the text says so twice (chapter intro: "the summation of the tangential contact forces"; 4.3.2,
                            # where G = 2 was tuned: "the sum of the x and y component forces measured in the fingertips");
                            # only the Figure 4.7 legend, describing a plot, says "average". mean = sum / n grasp fingertips.
  arm_samples: 10           # release_test=net only: samples (0.2 s) of load along gravity before the test is armed

# The controller's posture generator (thesis Fig. 4.4, tensorsyn/control/policy.py): the cVAE
# decoder at one latent point per grasp. A partial: the runner gives model, controller, grasp type.
policy:
  _target_: tensorsyn.control.SynergyForcePolicy
  _partial_: true
  on_fault: error           # error | hold (keep the last posture on a NaN reading)
  aperture: true            # grasp size = decoded fingertip aperture (m), not the raw condition value
  condition_range: null     # m: [lo, hi] grasp-size conditions tabulated for the aperture map (the controller's range);
                            # null: the grasp type's training grasp sizes (the decoder is not asked to extrapolate)
  condition_points: 76

# The force experiments' world (tasks/force/task.py ForceTask): the hand on a wrist that follows the
# recorded waypoints, one prop on its support, a simulated person. A partial: the runner
# (tensorsyn/control/experiment.py) completes it with each experiment and prop.
# Its sensor and person: the defaults above (conf/force_task/sensor/, conf/force_task/person/).
task:
  _target_: tasks.force.ForceTask
  _partial_: true
  _convert_: all
  hand: ${hand}
  physics: ${physics}
  wrist:                    # what carries the hand along the waypoints (tasks/force/wrist.py)
    _target_: tasks.force.wrist.mount
    _partial_: true           # a fresh one per task: an arm's wrist holds its robot and tracking error
    robot: ${oc.select:robot,null}     # null: WeldedWrist, the free wrist welded to the mocap target; robot=jaco: ArmWrist
    base_offsets: ${robot_base_offsets}
  control_timestep: 0.02    # s: the FTS-3 sensors' 50 Hz (physics at physics.timestep)
  condim: 4                 # hand-prop contacts: sliding + torsional friction (a fingertip pad has a contact patch);
                            # condim 3 (no torsion) lets two-finger holds spin about the contact line (cup dropped at let-go)
  support_margin: 0.01      # m: the pick and place supports reach this far beyond the prop's largest half-size
  friction_jitter: 0.2      # the prop's sliding friction x U(0.8, 1.2) per episode (seeded): 5 seeds = 5 frictions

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
