"""MuJoCo solver options as configuration, applied to an ``MjSpec`` or an mjcf ``RootElement``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco

_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
_SOLVERS = {"pgs": mujoco.mjtSolver.mjSOL_PGS, "cg": mujoco.mjtSolver.mjSOL_CG, "newton": mujoco.mjtSolver.mjSOL_NEWTON}

_MJCF_SOLVER_NAMES = {"pgs": "PGS", "cg": "CG", "newton": "Newton"}


@dataclass
class PhysicsOptions:
    """Contact and integration settings (see ``conf/physics/grasp.yaml`` for why these defaults)."""

    timestep: float = 0.002
    cone: str = "elliptic"
    impratio: float = 10.0
    solver: str = "newton"
    iterations: int = 50
    noslip_iterations: int = 0
    gravity: Sequence[float] = (0.0, 0.0, -9.81)

    def __post_init__(self) -> None:
        if self.cone not in _CONES:
            raise ValueError(f"physics.cone={self.cone!r}: expected one of {list(_CONES)}")
        if self.solver not in _SOLVERS:
            raise ValueError(f"physics.solver={self.solver!r}: expected one of {list(_SOLVERS)}")
        if self.timestep <= 0:
            raise ValueError(f"physics.timestep={self.timestep}: must be positive")
        self.gravity = [float(g) for g in self.gravity]

    def apply_to_spec(self, spec: mujoco.MjSpec) -> None:
        opt = spec.option
        opt.timestep = self.timestep
        opt.cone = _CONES[self.cone]
        opt.impratio = self.impratio
        opt.solver = _SOLVERS[self.solver]
        opt.iterations = self.iterations
        opt.noslip_iterations = self.noslip_iterations
        opt.gravity = self.gravity

    def apply_to_mjcf(self, root) -> None:
        """Set the same options on a dm-control ``mjcf.RootElement`` (composer worlds)."""
        o = root.option
        o.timestep, o.cone, o.impratio = self.timestep, self.cone, self.impratio
        o.solver = _MJCF_SOLVER_NAMES[self.solver]
        o.iterations, o.noslip_iterations, o.gravity = self.iterations, self.noslip_iterations, self.gravity
