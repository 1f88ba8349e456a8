"""Grasp-size controller + conditional synergy decoder: force reading in, posture out (thesis Fig. 4.4).

The decoder is a cVAE conditioned on ``grasp_type`` and ``grasp_size``. **One latent point is
sampled from the prior N(0, I) at GRASP start (``reset``) and kept for the whole episode**: only
the grasp size (from the controller) and the grasp type change the decoded posture, so the hand
closes and opens along one synergy-consistent family of postures.

``feedback=False`` is the open-loop baseline: the grasp size is whatever the caller wrote into
the TensorDict (e.g. a fixed dataset value), and no force is read.

A posture that is not finite is never returned: with ``on_fault="hold"`` the last good posture is
repeated (and ``controller.fault`` set), otherwise a ``ValueError`` is raised.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.control.grasp_size import FAULT_POLICIES, GraspSizeController
from tensorsyn.control.keys import FAULT, GRASP_SIZE, GRASP_TYPE, POSTURE
from tensorsyn.synergy.keys import CONDITION, SYNERGY_Z

REQUIRED_CONDITION = (GRASP_TYPE, GRASP_SIZE)


class SynergyForcePolicy(TensorDictModuleBase):
    """(fingertip_force, fingertip_rotation, controller state) -> grasp_size, grasp_state, posture."""

    def __init__(self, model, controller: GraspSizeController | None, grasp_type: str, grasp_types, *,
                 on_fault: str = "error"):
        super().__init__()
        missing = [k for k in REQUIRED_CONDITION if k not in model.condition_keys]
        if missing:
            raise ValueError(f"the synergy model is conditioned on {model.condition_keys}; the force controller "
                             f"needs {list(REQUIRED_CONDITION)} (train with model.condition_keys=[grasp_type,grasp_size])")
        grasp_types = list(grasp_types)
        if grasp_type not in grasp_types:
            raise ValueError(f"grasp_type={grasp_type!r} not in {grasp_types}")
        if on_fault not in FAULT_POLICIES:
            raise ValueError(f"on_fault={on_fault!r}: expected one of {FAULT_POLICIES}")
        self.model, self.controller, self.on_fault = model, controller, on_fault
        self.grasp_type = torch.nn.functional.one_hot(torch.tensor(grasp_types.index(grasp_type)), len(grasp_types)).float()
        self.conditioner = model.conditioner
        self.decoder = model.decoder
        self.in_keys = list(controller.in_keys) if controller is not None else [GRASP_SIZE]
        self.out_keys = (list(controller.out_keys) if controller is not None else []) + [POSTURE]

    @property
    def feedback(self) -> bool:
        return self.controller is not None

    def reset(self, generator: torch.Generator, grasp_size: float, z: torch.Tensor | None = None) -> TensorDict:
        """Start of GRASP: controller state, the episode's latent point (a prior sample unless ``z``
        is given) and its posture."""
        td = self.controller.reset() if self.feedback else TensorDict({GRASP_SIZE: torch.tensor(float(grasp_size), dtype=torch.float64)}, [])
        if self.feedback:
            td.set(GRASP_SIZE, torch.tensor(float(grasp_size), dtype=torch.float64).clamp(self.controller.g_min, self.controller.g_max))
        td.set(SYNERGY_Z, torch.randn(self.model.latent_dim, generator=generator) if z is None else z.float())
        td.set(GRASP_TYPE, self.grasp_type)
        td.set(POSTURE, torch.full((self.model.hand.n_joints,), float("nan")))
        return self.decode(td, first=True)

    def decode(self, td: TensorDictBase, first: bool = False) -> TensorDictBase:
        """Posture for the TensorDict's grasp size and grasp type, at the episode's latent point."""
        last = td.get(POSTURE)
        sizes = td.get(GRASP_SIZE)
        td.set(GRASP_SIZE, sizes.to(torch.float32))
        with torch.no_grad():
            self.decoder(self.conditioner(td))
        td.set(GRASP_SIZE, sizes)
        posture = td.get(POSTURE)
        if not bool(torch.isfinite(posture).all()):
            if self.on_fault == "error" or first:
                raise ValueError(f"the decoder returned a non-finite posture at grasp_size={sizes.tolist()}")
            td.set(POSTURE, last)
            td.set(FAULT, torch.ones_like(sizes, dtype=torch.bool))
        td.exclude(CONDITION, inplace=True)
        return td

    def postures(self, td: TensorDictBase, sizes: torch.Tensor) -> torch.Tensor:
        """Postures [n, n_joints] at grasp sizes ``sizes`` [n], with ``td``'s latent point and grasp type."""
        batch = TensorDict({GRASP_SIZE: sizes.to(torch.float32), GRASP_TYPE: self.grasp_type.expand(len(sizes), -1),
                            SYNERGY_Z: td.get(SYNERGY_Z).expand(len(sizes), -1)}, [len(sizes)])
        with torch.no_grad():
            return self.decoder(self.conditioner(batch)).get(POSTURE)

    def encode(self, posture: torch.Tensor, grasp_size: float) -> torch.Tensor:
        """Posterior mean latent point of ``posture`` at this grasp type and ``grasp_size``."""
        batch = TensorDict({GRASP_SIZE: torch.tensor([grasp_size], dtype=torch.float32), POSTURE: posture.float()[None],
                            GRASP_TYPE: self.grasp_type[None]}, [1])
        with torch.no_grad():
            return self.model.encode(batch.get(POSTURE), self.conditioner(batch).get(CONDITION))[0][0]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        if self.feedback:
            self.controller(td)
            if bool(td.get(FAULT).any()):
                return td  # hold the last posture: nothing trustworthy to decode from
        return self.decode(td)
