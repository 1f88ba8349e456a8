"""Grasp-size controller + conditional synergy decoder: force reading in, posture out (thesis Fig. 4.4).

The decoder is a cVAE conditioned on ``grasp_type`` and ``grasp_size``. **One latent point is
sampled from the prior N(0, I) at GRASP start (``reset``) and kept for the whole episode**: only
the grasp size (from the controller) and the grasp type change the decoded posture, so the hand
closes and opens along one synergy-consistent family of postures.

``feedback=False`` is the open-loop baseline: the grasp size is whatever the caller wrote into
the TensorDict (e.g. a fixed dataset value), and no force is read.

``aperture=hand``: the grasp size the controller commands is the decoded posture's fingertip
aperture (``HandKinematics.grasp_size``, metres), not the raw condition value. A cVAE uses its
grasp-size condition only loosely (here a condition sweep of 0-15 cm moved the decoded fingertips
by about 3 cm), so eqs 4.2-4.3's metres would otherwise not be metres at the fingertips. At
``reset`` the decoded family at the episode's latent point is tabulated over condition values and
``decode`` inverts that table (its running maximum, so the map is monotone).

A posture that is not finite is never returned: with ``on_fault="hold"`` the last good posture is
repeated (and ``controller.fault`` set), otherwise a ``ValueError`` is raised.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase

from tensorsyn.control.grasp_size import FAULT_POLICIES, GraspSizeController
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.control.keys import FAULT, GRASP_SIZE, GRASP_TYPE, POSTURE
from tensorsyn.synergy.keys import CONDITION, SYNERGY_Z

REQUIRED_CONDITION = (GRASP_TYPE, GRASP_SIZE)


class SynergyForcePolicy(TensorDictModuleBase):
    """(fingertip_force, fingertip_rotation, controller state) -> grasp_size, grasp_state, posture."""

    def __init__(self, model, controller: GraspSizeController | None, grasp_type: str, grasp_types, *,
                 on_fault: str = "error", aperture: HandSpec | None = None, condition_range: tuple[float, float] = (0.0, 0.15)):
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
        self._kinematics = HandKinematics(aperture) if aperture is not None else None
        self._conditions = torch.linspace(*condition_range, 76)
        self._table: tuple[torch.Tensor, torch.Tensor] | None = None
        self.grasp_type_name = grasp_type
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
        if self.aperture:
            fk = self._kinematics.grasp_size(self.postures(td, self._conditions).double())
            self._table = (torch.cummax(fk, 0).values, self._conditions.double())
            if float(self._table[0][-1] - self._table[0][0]) < 1e-3:
                raise ValueError(f"the cVAE's decoded {self.grasp_type_name!r} family spans "
                                 f"under 1 mm of fingertip aperture over grasp_size condition "
                                 f"{self._conditions[0].item():.3f}-{self._conditions[-1].item():.3f}: it ignores "
                                 f"its grasp-size condition (train longer, or aperture=None)")
        return self.decode(td, first=True)

    @property
    def aperture(self) -> bool:
        return self._kinematics is not None

    @property
    def aperture_range(self) -> tuple[float, float]:
        """(smallest, largest) fingertip aperture (m) the episode's posture family reaches."""
        if self._table is None:
            raise RuntimeError("aperture_range needs aperture=hand and a reset")
        return float(self._table[0][0]), float(self._table[0][-1])

    def condition(self, sizes: torch.Tensor) -> torch.Tensor:
        """The cVAE grasp-size condition for commanded grasp sizes (the identity unless ``aperture``)."""
        if not self.aperture:
            return sizes
        fk, cond = self._table
        return torch.as_tensor(np.interp(sizes.double().numpy(), fk.numpy(), cond.numpy()), dtype=sizes.dtype)

    def decode(self, td: TensorDictBase, first: bool = False) -> TensorDictBase:
        """Posture for the TensorDict's grasp size and grasp type, at the episode's latent point."""
        last = td.get(POSTURE)
        sizes = td.get(GRASP_SIZE)
        td.set(GRASP_SIZE, self.condition(sizes).to(torch.float32))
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
        """Postures [n, n_joints] at condition values ``sizes`` [n], with ``td``'s latent point and grasp type."""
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
