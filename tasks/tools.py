"""Tool props for task-oriented grasping: a :class:`tensorsyn.tools.ToolSpec` as one rigid body.

The parts are geoms directly in the entity's worldbody, so ``arena.add_free_entity(prop)`` gives a
single free body whose mass and inertia MuJoCo sums from the parts. Cylinders and capsules are
turned from MuJoCo's z onto the tool's long axis x.
"""

from __future__ import annotations

from dm_control import composer, mjcf

from tensorsyn.tools import ToolSpec

_Z_TO_X = [0.7071067811865476, 0.0, 0.7071067811865476, 0.0]


class ToolProp(composer.Entity):
    """A hammer, flashlight or light bulb made of its spec's primitive parts."""

    def _build(self, spec: ToolSpec, condim: int = 4, name: str | None = None):
        if condim not in (3, 4, 6):
            raise ValueError(f"condim={condim}: expected 3, 4 or 6")
        self._spec = spec
        self._mjcf_root = mjcf.RootElement(model=name or spec.name)
        self._geoms = []
        for part in spec.parts:
            extra = {"quat": _Z_TO_X} if part.shape in ("cylinder", "capsule") else {}
            self._geoms.append(self._mjcf_root.worldbody.add(
                "geom", name=part.name, type=part.shape, size=list(part.size), pos=list(part.pos),
                mass=part.mass, friction=list(spec.friction), rgba=list(spec.rgba), condim=condim, **extra))

    @property
    def spec(self) -> ToolSpec:
        return self._spec

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def geoms(self) -> list:
        return self._geoms
