"""In-hand regrasping in simulation (thesis 3.1.4, 3.2.3): latent-interpolated trajectories of
every synergy model executed by the Shadow hand's position actuators in MuJoCo.

``protocol`` (perturbations, control schedule, held test: shared with ``tasks/regrasp.py``),
``execute`` (batched ``mujoco.rollout`` physics), ``grasps`` (grasp and pair selection), ``models``
(the trajectory variants), ``experiment`` (the protocol over models x pairs x runs), ``report``.
"""

from tensorsyn.regrasp.execute import RegraspExecutor
from tensorsyn.regrasp.experiment import NoValidExecutions, require_executions, run_experiment, trajectories
from tensorsyn.regrasp.grasps import GraspSet, ordered_pairs, select_grasps
from tensorsyn.regrasp.protocol import HoldOutcome, RegraspConfig, StartPerturbation, run_seed

__all__ = ["RegraspExecutor", "NoValidExecutions", "require_executions", "run_experiment", "trajectories", "ordered_pairs", "select_grasps", "GraspSet",
           "HoldOutcome", "RegraspConfig", "StartPerturbation", "run_seed"]
