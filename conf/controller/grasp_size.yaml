# Tactile grasp-size controller (thesis 4.2, parameters 4.3.2). Forces in N, grasp size in m.
# f_offset, gain and the filter constants are the thesis' values (the units carry over).
# K does not carry over: the thesis' K = 100 is per unit of the RH8D's grasp-size variable, at
# its fingertip stiffness. Here K is metres of fingertip aperture per newton per 50 Hz sample, set
# for the simulated Shadow hand: the grip stiffness times K should stay below 1 for a stable loop
# with servo lag. At kp = 1 N m/rad the grip stiffness is about 100-300 N/m (K = 0.004); the hand's
# servos have kp = 5 (conf/hand/shadow.yaml `actuator`), so the grip is ~5x stiffer and
# K = 0.004 / 5 = 0.0008 keeps the same loop gain (K = 0.004 there oscillated: 0.037-0.061 m, kN spikes).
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
