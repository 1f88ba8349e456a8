"""Hand descriptions (from Hydra config), MJCF loading, batched forward kinematics."""

from tensorsyn.hands.spec import ContactPoint, GraspTypeSpec, HandSpec
from tensorsyn.hands.mjcf import hand_spec_to_mjspec, hand_model
from tensorsyn.hands.kinematics import HandKinematics

__all__ = ["ContactPoint", "GraspTypeSpec", "HandSpec", "hand_spec_to_mjspec", "hand_model", "HandKinematics"]
