"""Tactile force control on conditional synergies (thesis chapter 4).

:class:`GraspSizeController` turns fingertip forces into a target grasp size (eqs. 4.1-4.3, the
GRASP / RELEASE logic of 4.2.2); :class:`SynergyForcePolicy` decodes that size and the grasp type
into a posture with a cVAE, one latent point per episode (row); :class:`ForceExperimentRunner`
runs the experiments of 4.3.3 on tasks it is given (``tasks.force.ForceTask``) and scores them.
"""

from tensorsyn.control.grasp_size import GRASP, RELEASE, GraspSizeController, angle_to_gravity
from tensorsyn.control.policy import SynergyForcePolicy
from tensorsyn.control.experiment import ForceExperimentRunner

__all__ = ["GRASP", "RELEASE", "ForceExperimentRunner", "GraspSizeController", "SynergyForcePolicy", "angle_to_gravity"]
