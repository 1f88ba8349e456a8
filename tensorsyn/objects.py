"""Primitive grasp objects (sphere, box, cylinder): geometry, graspable sides, signed distance.

An object is described once (``conf/objects/*.yaml``) and used by the composer props (:mod:`tensorsyn.sim.props`),
the grasp synthesizer (its torch signed-distance function) and the dataset labels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import torch

# The object vocabulary: shapes (one-hot order in datasets) and size labels (thesis 3.2.1).
OBJECT_SHAPES = ("sphere", "box", "cylinder")
SIZE_LABELS = {"small": 0.0, "medium": 0.5, "large": 1.0}


# Object-frame axis of the opposition for each graspable side.
_SIDES = {
    "sphere": {"any": (0.0, 0.0, 1.0)},
    "box": {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)},
    "cylinder": {"radial": (1.0, 0.0, 0.0), "axial": (0.0, 0.0, 1.0)},
}
_N_SIZE = {"sphere": 1, "box": 3, "cylinder": 2}


@dataclass
class ObjectSpec:
    """A primitive object. ``size`` follows MuJoCo geom conventions (radius, half sizes, half height).

    The mass is the primitive's volume times ``density`` (kg/m^3): the whole volume for a ``solid``
    object, a closed shell of thickness ``wall`` (m) for a ``hollow`` one, so that an object weighs
    what a real object of that size and material weighs. An explicit ``mass`` (kg, a measured
    household object) wins over the density.
    """

    name: str
    shape: str
    size: Sequence[float]
    size_label: str = "medium"
    mass: float | None = None
    density: float | None = None
    interior: str = "solid"
    wall: float | None = None
    friction: Sequence[float] = (1.0, 0.01, 0.0001)
    rgba: Sequence[float] = (0.8, 0.2, 0.2, 1.0)
    sides: Sequence[str] | None = None
    in_dataset: bool = True

    def __post_init__(self) -> None:
        if self.shape not in _SIDES:
            raise ValueError(f"object {self.name!r}: shape {self.shape!r} is not one of {OBJECT_SHAPES}")
        self.size = [float(s) for s in self.size]
        if len(self.size) != _N_SIZE[self.shape] or min(self.size) <= 0:
            raise ValueError(f"object {self.name!r}: a {self.shape} needs {_N_SIZE[self.shape]} positive sizes, got {self.size}")
        if self.size_label not in SIZE_LABELS:
            raise ValueError(f"object {self.name!r}: size_label {self.size_label!r} not in {list(SIZE_LABELS)}")
        self.sides = list(self.sides) if self.sides is not None else list(_SIDES[self.shape])
        for s in self.sides:
            if s not in _SIDES[self.shape]:
                raise ValueError(f"object {self.name!r}: a {self.shape} has sides {list(_SIDES[self.shape])}, not {s!r}")
        self.friction = [float(f) for f in self.friction]
        if self.mass is None:
            self.mass = self._mass_from_density()
        if not self.mass > 0:
            raise ValueError(f"object {self.name!r}: mass must be positive, got {self.mass}")
        self.mass = float(self.mass)

    def _mass_from_density(self) -> float:
        if self.density is None or not self.density > 0:
            raise ValueError(f"object {self.name!r}: give a positive `density` (kg/m^3) or a measured `mass` (kg), "
                             f"got density={self.density}")
        if self.interior == "solid":
            return float(self.density) * self.volume()
        if self.interior != "hollow":
            raise ValueError(f"object {self.name!r}: interior {self.interior!r} is not solid or hollow")
        if self.wall is None or not 0 < self.wall < min(self.size):
            raise ValueError(f"object {self.name!r}: a hollow object needs 0 < wall < {min(self.size)} m, got {self.wall}")
        inner = [s - float(self.wall) for s in self.size]
        return float(self.density) * (self.volume() - self.volume(inner))

    def volume(self, size: Sequence[float] | None = None) -> float:
        """Volume (m^3) of this primitive, or of the same primitive with ``size`` (an inner shell)."""
        s = self.size if size is None else size
        if self.shape == "sphere":
            return 4.0 / 3.0 * math.pi * s[0] ** 3
        if self.shape == "box":
            return 8.0 * s[0] * s[1] * s[2]
        return math.pi * s[0] ** 2 * 2.0 * s[1]

    @property
    def shape_index(self) -> int:
        return OBJECT_SHAPES.index(self.shape)

    @property
    def size_value(self) -> float:
        """The thesis' continuous size label: large 1.0, medium 0.5, small 0.0."""
        return SIZE_LABELS[self.size_label]

    def side_axis(self, side: str) -> torch.Tensor:
        return torch.tensor(_SIDES[self.shape][side], dtype=torch.float64)

    def width(self, axis: int) -> float:
        """Object width (m) along axis 0, 1 or 2 (x, y, z) of the object frame (the MuJoCo geom frame)."""
        if self.shape == "sphere":
            return 2.0 * self.size[0]
        if self.shape == "box":
            return 2.0 * self.size[axis]
        return 2.0 * (self.size[1] if axis == 2 else self.size[0])  # cylinder: radius, half-length along z

    def side_width(self, side: str) -> float:
        """Object width (m) along a named side's opposition axis: :meth:`width` of that axis."""
        return self.width(int(self.side_axis(side).abs().argmax()))

    def size_vector(self) -> torch.Tensor:
        """Sizes padded to 3 entries, the layout ``batched_sdf`` takes."""
        return torch.tensor(self.size + [0.0] * (3 - len(self.size)), dtype=torch.float64)

    def sdf(self, p: torch.Tensor) -> torch.Tensor:
        """Signed distance (m) of object-frame points ``p`` [..., 3] to the surface (negative inside)."""
        shape = torch.full(p.shape[:-1], self.shape_index)
        return batched_sdf(shape, self.size_vector().to(p.dtype).expand(p.shape), p)


def batched_sdf(shape: torch.Tensor, size: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """Signed distance for mixed shapes: ``shape`` [...] index into OBJECT_SHAPES, ``size`` [..., 3] padded
    MuJoCo sizes, ``p`` [..., 3] object-frame points. Differentiable in ``p`` (the synthesizer's IK)."""
    sphere = p.norm(dim=-1) - size[..., 0]
    q = p.abs() - size
    box = q.clamp(min=0).norm(dim=-1) + q.max(dim=-1).values.clamp(max=0)
    d = torch.stack([p[..., :2].norm(dim=-1) - size[..., 0], p[..., 2].abs() - size[..., 1]], dim=-1)
    cylinder = d.clamp(min=0).norm(dim=-1) + d.max(dim=-1).values.clamp(max=0)
    return torch.where(shape == 0, sphere, torch.where(shape == 1, box, cylinder))


def batched_normal(shape: torch.Tensor, size: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """Outward unit surface normal at (near-surface) object-frame points, same layout as ``batched_sdf``."""
    eps = 1e-9
    sphere = p / (p.norm(dim=-1, keepdim=True) + eps)
    q = p.abs() - size
    face = torch.nn.functional.one_hot(q.argmax(dim=-1), 3).to(p.dtype)
    box = face * torch.sign(p)
    radial = torch.cat([p[..., :2], torch.zeros_like(p[..., 2:])], dim=-1)
    radial = radial / (radial.norm(dim=-1, keepdim=True) + eps)
    axial = torch.zeros_like(p)
    axial[..., 2] = torch.sign(p[..., 2])
    on_side = (p[..., :2].norm(dim=-1) - size[..., 0]) > (p[..., 2].abs() - size[..., 1])
    cylinder = torch.where(on_side[..., None], radial, axial)
    s = shape[..., None]
    return torch.where(s == 0, sphere, torch.where(s == 1, box, cylinder))


@dataclass
class ObjectSet:
    """A named collection of objects, in a fixed order (the dataset's ``object_id`` indexes it)."""

    objects: Mapping[str, Mapping] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.specs = {name: ObjectSpec(name=name, **dict(cfg)) for name, cfg in dict(self.objects).items()}

    def __getitem__(self, name: str) -> ObjectSpec:
        try:
            return self.specs[name]
        except KeyError:
            raise KeyError(f"unknown object {name!r}; known: {list(self.specs)}") from None

    def __iter__(self):
        return iter(self.specs.values())

    def names(self) -> list[str]:
        return list(self.specs)

    def dataset_objects(self) -> list[ObjectSpec]:
        return [o for o in self.specs.values() if o.in_dataset]
