# The controller's posture generator (thesis Fig. 4.4, tensorsyn/control/policy.py): the cVAE
# decoder at one latent point per grasp. A partial: the runner gives model, controller, grasp type.
_target_: tensorsyn.control.SynergyForcePolicy
_partial_: true
on_fault: error           # error | hold (keep the last posture on a NaN reading)
aperture: true            # grasp size = decoded fingertip aperture (m), not the raw condition value
condition_range: null     # m: [lo, hi] grasp-size conditions tabulated for the aperture map (the controller's range);
                          # null: the grasp type's training grasp sizes (the decoder is not asked to extrapolate)
condition_points: 76
