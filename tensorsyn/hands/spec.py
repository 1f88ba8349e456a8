"""A hand described by configuration: which MJCF, which joints in which order, which points touch.

Everything hand-specific that the rest of tensorsyn needs lives here, so a new hand is a new YAML
file under ``conf/hand/`` and no code.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import torch

from tensorsyn.paths import resolve_path


ROLES = ("thumb", "index", "middle")  # the digit roles a task may ask a hand for (``HandSpec.roles``)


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


def _mount_pose(hand: str, mount: Mapping[str, Any] | None) -> dict | None:
    """``mount`` as ``{pos: (3,), quat: (4,) wxyz}`` (from either form), or None."""
    if mount is None:
        return None
    import numpy as np

    from tensorsyn.hands.fitting import mat_quat, mount_rotation

    m = {str(k): v for k, v in dict(mount).items()}
    vec = {k: np.asarray(list(v), dtype=float) for k, v in m.items()}
    forms = ({"quat"}, {"fingers", "palm"})
    form = next((f for f in forms if set(m) - {"pos"} == f), None)
    sizes = {"pos": 3, "quat": 4, "fingers": 3, "palm": 3}
    if form is None or any(v.shape != (sizes[k],) or not np.isfinite(v).all() for k, v in vec.items()):
        raise ValueError(f"hand {hand!r}: `mount` must be {{pos: [3], quat: [w, x, y, z]}} or "
                         f"{{fingers: [3], palm: [3]}} (pos optional), got {m}")
    if "quat" in form:
        if np.linalg.norm(vec["quat"]) < 1e-9:
            raise ValueError(f"hand {hand!r}: mount.quat is zero")
        quat = vec["quat"] / np.linalg.norm(vec["quat"])
    else:
        f, p = vec["fingers"], vec["palm"]
        if np.linalg.norm(np.cross(f, p)) < 1e-6 * np.linalg.norm(f) * np.linalg.norm(p) or np.linalg.norm(f) < 1e-9:
            raise ValueError(f"hand {hand!r}: mount.fingers {f.tolist()} and mount.palm {p.tolist()} must be "
                             f"non-zero and not parallel")
        quat = mat_quat(mount_rotation(f, p))
    return {"pos": tuple(vec.get("pos", np.zeros(3)).tolist()), "quat": tuple(quat.tolist())}


@dataclass
class HandSpec:
    """A hand: MJCF source, joint order, couplings, fingertips, contact points and grasp types.

    ``palm_body`` is the body an arm controls (the end effector); ``palm_normal`` the outward palm
    normal in the ``frame_body`` frame (unit vector, normalised here); ``digits`` maps each digit to
    its bodies (base to tip; used to tell finger contacts from palm contacts); ``pads`` maps each
    fingertip of ``fingertips`` to its pad contact point in ``points`` (sensor frames, force control).
    ``actuator`` ({kp: N m/rad, force_range: N m, source: str}) is the finger servo strength, set on
    every position actuator of the hand when the model is built, so every chapter grips with the same
    hand; left out, the MJCF's own gains and force ranges are used unchanged.
    ``mount`` makes the ``root_body`` frame the mount frame launchers assume (fingers +z, palm -y, the
    Shadow's): ``{pos, quat}`` (wxyz, the MJCF root frame's pose in it) or named axes ``{fingers, palm}``
    (optionally ``pos``) in the MJCF's root frame, turned into the rotation taking the fingers to +z and
    the outward palm normal to -y; the loader re-expresses the root's contents by it. Left out, the
    root body is only put at the origin with identity orientation. ``collision_boxes`` names mesh collision
    geoms (or bodies) that are fitted with a box, not a capsule (:mod:`tensorsyn.hands.mjcf`).
    ``world_quat`` (w, x, y, z) is the mount's orientation in a world where gravity is -z: where every
    launcher and task puts the hand (palm down for the shared mount convention below).
    ``roles`` maps a digit role of :data:`ROLES` to the fingertip playing it (``{thumb: th, index: ff,
    middle: mf}``): what a task asks for by role (:meth:`role_tips`) never depends on the order of ``fingertips``.
    Body names are checked against the MJCF when it is compiled (:func:`tensorsyn.hands.hand_model`).
    """

    name: str
    mjcf: str
    root_body: str
    frame_body: str
    joints: Sequence[str]
    fingertips: Mapping[str, str]
    grasp_size_tips: Sequence[str]
    points: Mapping[str, Mapping[str, Any]]
    grasp_types: Mapping[str, Mapping[str, Any]]
    palm_body: str
    palm_normal: Sequence[float]
    digits: Mapping[str, Sequence[str]]
    pads: Mapping[str, str]
    world_quat: Sequence[float]
    coupled: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fixed_joints: Sequence[str] = ()
    gravcomp: bool = True
    actuator: Mapping[str, Any] | None = None
    mount: Mapping[str, Any] | None = None
    collision_boxes: Sequence[str] = ()
    roles: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.joints = list(self.joints)
        self.mount = _mount_pose(self.name, self.mount)
        self.collision_boxes = [str(n) for n in self.collision_boxes]
        if self.actuator is not None:
            a = dict(self.actuator)
            if set(a) != {"kp", "force_range", "source"} or not float(a["kp"]) > 0 or not float(a["force_range"]) > 0:
                raise ValueError(f"hand {self.name!r}: `actuator` must be {{kp: >0, force_range: >0, source: str}}, got {a}")
            self.actuator = {"kp": float(a["kp"]), "force_range": float(a["force_range"]), "source": str(a["source"])}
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
        normal = torch.as_tensor(list(self.palm_normal), dtype=torch.float64)
        if normal.shape != (3,) or not torch.isfinite(normal).all() or normal.norm() < 1e-9:
            raise ValueError(f"hand {self.name!r}: palm_normal must be a non-zero 3-vector, got {list(self.palm_normal)}")
        self.palm_normal = tuple((normal / normal.norm()).tolist())
        quat = torch.as_tensor(list(self.world_quat), dtype=torch.float64)
        if quat.shape != (4,) or not torch.isfinite(quat).all() or quat.norm() < 1e-9:
            raise ValueError(f"hand {self.name!r}: world_quat must be a non-zero quaternion (w, x, y, z), "
                             f"got {list(self.world_quat)}")
        self.world_quat = tuple((quat / quat.norm()).tolist())
        self.digits = {str(d): [str(b) for b in bodies] for d, bodies in dict(self.digits).items()}
        for d, bodies in self.digits.items():
            if not bodies:
                raise ValueError(f"hand {self.name!r}: digits.{d} lists no bodies")
        all_digit_bodies = [b for bodies in self.digits.values() for b in bodies]
        if len(set(all_digit_bodies)) != len(all_digit_bodies):
            raise ValueError(f"hand {self.name!r}: a body appears in more than one entry of `digits`")
        if self.palm_body in all_digit_bodies:
            raise ValueError(f"hand {self.name!r}: palm_body {self.palm_body!r} is also listed in `digits`")
        self.pads = {str(t): str(p) for t, p in dict(self.pads).items()}
        for tip in self.fingertips:
            if tip not in self.pads:
                raise ValueError(f"hand {self.name!r}: `pads` has no entry for fingertip {tip!r}")
        for tip, point in self.pads.items():
            if tip not in self.fingertips:
                raise ValueError(f"hand {self.name!r}: `pads` names unknown fingertip {tip!r}")
            if point not in self.points:
                raise ValueError(f"hand {self.name!r}: pads.{tip} names unknown point {point!r} (not in `points`)")
        self.roles = {str(r): str(t) for r, t in dict(self.roles).items()}
        for role, tip in self.roles.items():
            if role not in ROLES:
                raise ValueError(f"hand {self.name!r}: roles.{role} is not a digit role; the roles are {list(ROLES)}")
            if tip not in self.fingertips:
                raise ValueError(f"hand {self.name!r}: roles.{role} names unknown fingertip {tip!r} "
                                 f"(fingertips: {list(self.fingertips)})")
        if len(set(self.roles.values())) != len(self.roles):
            raise ValueError(f"hand {self.name!r}: `roles` gives one fingertip more than one role: {self.roles}")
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
    def digest(self) -> str:
        """A hash of every configured field and of the MJCF file's bytes: a changed contact point, rest
        pose or mesh gives a new synthesis checkpoint identity, so old shards are not reused for it."""
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        text = json.dumps(fields, sort_keys=True, default=str).encode() + self.mjcf_path.read_bytes()
        return hashlib.sha256(text).hexdigest()[:16]

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def role_tips(self, *roles: str) -> list[str]:
        """The fingertips (keys of ``fingertips``) playing ``roles`` (of :data:`ROLES`), from the YAML's
        ``roles``, never from the order of ``fingertips``; a role the hand does not declare is an error
        naming the roles asked for."""
        missing = [r for r in roles if r not in self.roles]
        if missing:
            raise ValueError(f"hand {self.name!r}: conf/hand/{self.name}.yaml `roles` must map {list(roles)} to "
                             f"fingertips (of {list(self.fingertips)}); it lacks {missing} (has {self.roles})")
        return [self.roles[r] for r in roles]

    def role_digit(self, role: str) -> str:
        """The digit (key of ``digits``) of the fingertip playing ``role``: the one holding its pad's body."""
        body = self.contact_points[self.pads[self.role_tips(role)[0]]].body
        digit = next((d for d, bodies in self.digits.items() if body in bodies), None)
        if digit is None:
            raise ValueError(f"hand {self.name!r}: the {role} pad's body {body!r} is in no entry of `digits`")
        return digit

    @property
    def independent_joints(self) -> list[int]:
        """Indices (into ``joints``) of the joints a posture sets freely: neither in ``fixed_joints``
        nor a ``coupled`` joint that follows its driver. The chapter-3 metrics are taken over these,
        so a held wrist or a tendon-coupled J0 does not count as error or motion twice."""
        dependent = set(self.fixed_joints) | set(dict(self.coupled))
        return [i for i, j in enumerate(self.joints) if j not in dependent]

    @property
    def grasp_type_names(self) -> list[str]:
        return list(self.grasp_type_specs)

    @property
    def body_names(self) -> list[str]:
        """Every body this config names (root, frame, palm, digits, contact points)."""
        names = [self.root_body, self.frame_body, self.palm_body]
        names += [b for bodies in self.digits.values() for b in bodies]
        names += [p.body for p in self.contact_points.values()]
        return list(dict.fromkeys(names))

    @property
    def mjcf_path(self):
        return resolve_path(self.mjcf)

    def joint_index(self, name: str) -> int:
        try:
            return self.joints.index(name)
        except ValueError:
            raise KeyError(f"hand {self.name!r} has no joint {name!r}") from None

    def apply_coupling(self, posture: torch.Tensor) -> torch.Tensor:
        """Return ``posture`` with each coupled joint set from its driver (J0 = ratio * J1), within the
        coupled joint's MJCF range (Shadow: 1.1418 x a fully bent J1 would pass J0's 90-degree limit)."""
        out = posture.clone()
        for name, c in dict(self.coupled).items():
            lo, hi = self._coupled_ranges()[name]
            out[..., self.joint_index(name)] = (c["ratio"] * posture[..., self.joint_index(c["driver"])]).clamp(lo, hi)
        return out

    def _coupled_ranges(self) -> dict[str, tuple[float, float]]:
        ranges = self.__dict__.get("_coupled_ranges_cache")
        if ranges is None:
            from tensorsyn.hands.mjcf import joint_limits  # compiles the MJCF once; mjcf imports this module

            limits = joint_limits(self).tolist()
            ranges = {name: tuple(limits[self.joint_index(name)]) for name in dict(self.coupled)}
            self.__dict__["_coupled_ranges_cache"] = ranges
        return ranges
