"""A hand described by configuration: which MJCF, which joints in which order, which points touch.

Everything hand-specific that the rest of tensorsyn needs lives here, so a new hand is a new YAML
file under ``conf/hand/`` and no code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import torch

from tensorsyn.paths import resolve_path


@dataclass(frozen=True)
class ContactPoint:
    """A point on a hand segment with its outward surface normal, both in the body frame."""

    name: str
    body: str
    geom: str
    pos: tuple[float, float, float]
    normal: tuple[float, float, float]


@dataclass(frozen=True)
class GraspTypeSpec:
    """One grasp type on this hand: which points oppose, where the object goes, how idle fingers rest."""

    name: str
    contacts: dict[str, int]
    opposition: tuple[str, str]
    rest: dict[str, float]


@dataclass
class HandSpec:
    """A hand: MJCF source, joint order, couplings, fingertips, contact points and grasp types."""

    name: str
    mjcf: str
    root_body: str
    frame_body: str
    joints: Sequence[str]
    fingertips: Mapping[str, str]
    grasp_size_tips: Sequence[str]
    points: Mapping[str, Mapping[str, Any]]
    grasp_types: Mapping[str, Mapping[str, Any]]
    coupled: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fixed_joints: Sequence[str] = ()
    touch_sensors_mjcf: str | None = None
    gravcomp: bool = True

    def __post_init__(self) -> None:
        self.joints = list(self.joints)
        if len(set(self.joints)) != len(self.joints):
            raise ValueError(f"hand {self.name!r}: duplicate names in `joints`")
        known = set(self.joints)
        for name, c in dict(self.coupled).items():
            if name not in known or c["driver"] not in known:
                raise ValueError(f"hand {self.name!r}: coupled joint {name!r} or its driver is not in `joints`")
        for name in self.fixed_joints:
            if name not in known:
                raise ValueError(f"hand {self.name!r}: fixed joint {name!r} is not in `joints`")
        for tip in self.grasp_size_tips:
            if tip not in self.fingertips:
                raise ValueError(f"hand {self.name!r}: grasp_size_tips names unknown fingertip {tip!r}")
        self.contact_points = {
            n: ContactPoint(n, p["body"], p["geom"], tuple(p["pos"]), tuple(p["normal"]))
            for n, p in dict(self.points).items()
        }
        self.grasp_type_specs = {}
        for n, g in dict(self.grasp_types).items():
            spec = GraspTypeSpec(n, {k: int(v) for k, v in dict(g["contacts"]).items()},
                                 tuple(g["opposition"]), {k: float(v) for k, v in dict(g.get("rest", {})).items()})
            for p in list(spec.contacts) + list(spec.opposition):
                if p not in self.contact_points:
                    raise ValueError(f"hand {self.name!r}: grasp type {n!r} names unknown point {p!r}")
            for j in spec.rest:
                if j not in known:
                    raise ValueError(f"hand {self.name!r}: grasp type {n!r} rests unknown joint {j!r}")
            self.grasp_type_specs[n] = spec

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def grasp_type_names(self) -> list[str]:
        return list(self.grasp_type_specs)

    @property
    def mjcf_path(self):
        return resolve_path(self.mjcf)

    def joint_index(self, name: str) -> int:
        try:
            return self.joints.index(name)
        except ValueError:
            raise KeyError(f"hand {self.name!r} has no joint {name!r}") from None

    def apply_coupling(self, posture: torch.Tensor) -> torch.Tensor:
        """Return ``posture`` with each coupled joint set from its driver (J0 = ratio * J1)."""
        out = posture.clone()
        for name, c in dict(self.coupled).items():
            out[..., self.joint_index(name)] = c["ratio"] * posture[..., self.joint_index(c["driver"])]
        return out
