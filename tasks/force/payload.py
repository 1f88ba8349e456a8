"""The prop's load: its mass, grown by coins poured in during the ``coin_<k>`` phases (thesis Figure 4.9)."""

from __future__ import annotations

import numpy as np


class Payload:
    """The prop body's mass and what MuJoCo derives from it, scalable during an episode.

    :meth:`set` scales the inertia alike, and the constants MuJoCo derives from the mass once, at
    compile time, alike (what ``mj_setConst`` would give; it cannot run here, the episode's collision
    bits differ from the compiled ones): the inverse weights that scale each contact's softness, the
    mass matrix diagonal at qpos0, the subtree masses. Left at the empty cup's 8 g, they made the
    contacts of the 233 g cup 29 times too soft: it crept out of a grip with 1.5 times the friction it needed.
    """

    def __init__(self, model, body: int, dofs: np.ndarray):
        self.body, self.dofs = body, dofs
        self.mass0, self._inertia0 = float(model.body_mass[body]), model.body_inertia[body].copy()
        self._derived0 = dict(body_invweight0=model.body_invweight0[body].copy(), dof_invweight0=model.dof_invweight0[dofs].copy(),
                              dof_M0=model.dof_M0[dofs].copy(), world_mass=float(model.body_subtreemass[0]))

    def set(self, model, mass: float) -> None:
        b, dofs, scale, c = self.body, self.dofs, mass / self.mass0, self._derived0
        model.body_mass[b], model.body_inertia[b] = mass, self._inertia0 * scale
        model.body_invweight0[b], model.dof_invweight0[dofs] = c["body_invweight0"] / scale, c["dof_invweight0"] / scale
        model.dof_M0[dofs] = c["dof_M0"] * scale
        model.body_subtreemass[b], model.body_subtreemass[0] = mass, c["world_mass"] + mass - self.mass0

    def pour(self, model, trajectory, tau: float, phase: str, coin_mass: float, pour: float) -> None:
        """At trajectory time ``tau``, in phase ``coin_<k>``: coin k poured in over ``pour`` s, the mass grows smoothly."""
        if phase.startswith("coin_"):
            k = int(phase.split("_")[1])
            share = min(1.0, (tau - trajectory.phase_start(phase)) / pour)
            self.set(model, self.mass0 + (k - 1 + share) * coin_mass)
