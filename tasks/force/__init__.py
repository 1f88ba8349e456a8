"""Chapter 4's world: the force experiments as composer tasks and their parts.

:class:`ForceTask` (the hand on a wrist following recorded waypoints, one prop, supports, a
simulated person), :class:`ForceExperiment` (one experiment of thesis 4.3.3, ``conf/force_experiment/``),
:class:`FingertipForceSensors` (the FTS-3 fingertip sensors), :class:`Person` (the handover partner)
and :class:`WristTrajectory` (the pre-recorded waypoints), :class:`WeldedWrist` and :class:`ArmWrist`
(what carries the hand along them), :mod:`~tasks.force.modes` (how an experiment starts and ends). The controller and the experiment
driver are library code: :mod:`tensorsyn.control`.
"""

from tasks.force.person import Person
from tasks.force.sensors import FingertipForceSensors
from tasks.force.experiment import ForceExperiment
from tasks.force.task import ForceTask
from tasks.force.waypoints import WristTrajectory
from tasks.force.wrist import ArmWrist, WeldedWrist

__all__ = ["ArmWrist", "FingertipForceSensors", "ForceExperiment", "ForceTask", "Person", "WeldedWrist", "WristTrajectory"]
