# Tactile grasp-size controller (thesis 4.2, parameters 4.3.2). Forces in N, grasp size in m.
# f_offset, gain and the filter constants are the thesis' values (the units carry over).
# K does not carry over: the thesis' K = 100 is per unit of the RH8D's grasp-size variable, at
# its fingertip stiffness. Here K is metres of grasp size per newton per 50 Hz sample, set for
# the simulated Shadow hand (position servos kp = 1 N m/rad): the grip stiffness, about 100-300 N
# per metre of grasp size, times K should stay well below 1 for a stable loop with servo lag.
_target_: tensorsyn.control.GraspSizeController
_partial_: true           # n_tips, tips, g_min, g_max come from the hand, grasp type and prop
f_offset: 0.05            # N, thesis: 50 mN (the empty plastic cup is not crushed)
gain: 2.0                 # G of eq. 4.1, thesis 2.0
K: 0.004                  # m/N per sample (see above)
width: 0.1                # N, w_thr: width of the dead band (not given in the thesis)
alpha_tangential: 0.7     # thesis 4.3.2
alpha_normal: 0.5         # thesis 4.3.2
release: true             # false: the no-release baseline
release_min_force: 0.03   # N, net world tangential force below which its direction is not trusted (sensor noise)
gravity: [0.0, 0.0, -9.81]
on_fault: error           # error | hold (keep the last posture on a NaN reading)
arm_samples: 10            # samples (0.2 s) of load along gravity before the release test is armed
