"""TensorDict keys of the force controller: it reads fingertip_force, writes grasp_size; the policy writes posture."""

from tensorsyn.data.schema import GRASP_SIZE, GRASP_TYPE, POSTURE

FINGERTIP_FORCE = "fingertip_force"          # [.., n_tips, 3] N, each fingertip's frame, z = normal (pressing > 0)
FINGERTIP_ROTATION = "fingertip_rotation"    # [.., n_tips, 3, 3] fingertip frame -> world
GRASP_STATE = ("controller", "grasp_state")  # [..] int64: GRASP 0, RELEASE 1
F_TANGENTIAL = ("controller", "f_t")         # filtered tangential force of eq. 4.1 (N, see grasp_size.py)
F_NORMAL = ("controller", "f_n")             # filtered mean normal force (N)
F_WORLD = ("controller", "f_world")          # filtered world-frame force the release test reads (N): net tangential or net
ARMED = ("controller", "armed")              # the release test is active
LOAD_COUNT = ("controller", "load_count")    # consecutive samples with a load along gravity
RELEASE_ENABLED = ("controller", "release_enabled")  # the caller may gate the release test (e.g. while closing)
F_LOW = ("controller", "f_low")              # thresholds of eq. 4.1 (N)
F_HIGH = ("controller", "f_high")
FAULT = ("controller", "fault")              # this step's reading was not finite: outputs held
APERTURE_TABLE = ("policy", "aperture")     # [.., n_conditions] decoded fingertip aperture (m) per condition value

__all__ = ["FINGERTIP_FORCE", "FINGERTIP_ROTATION", "GRASP_SIZE", "GRASP_STATE", "GRASP_TYPE", "POSTURE",
           "F_TANGENTIAL", "F_NORMAL", "F_WORLD", "ARMED", "LOAD_COUNT", "RELEASE_ENABLED", "F_LOW", "F_HIGH", "FAULT", "APERTURE_TABLE"]
