"""6-DoF grasp pose sampling for precision grasps (thesis chapter 5).

Data generation (prior postures, the opposition heuristic, physics execution, sharded storage) and
the posture -> position -> rotation cVAE cascade with its von Mises-Fisher rotation head.
"""

from tensorsyn.sampling.execution import ExecutionConfig, ExecutionResult, GraspExecutor
from tensorsyn.sampling.heuristic import CHAPTER5_TYPES, OppositionHeuristic
from tensorsyn.sampling.sampler import GraspSampler, load_sampler

__all__ = ["CHAPTER5_TYPES", "ExecutionConfig", "ExecutionResult", "GraspExecutor", "GraspSampler",
           "OppositionHeuristic", "load_sampler"]
