"""A grasp object as a composer entity: one primitive geom, free to move once attached."""

from __future__ import annotations

from dm_control import composer, mjcf

from tensorsyn.objects import ObjectSpec


class Prop(composer.Entity):
    """One sphere / box / cylinder geom from an :class:`ObjectSpec`.

    The geom sits directly in the worldbody, so ``arena.add_free_entity(prop)`` gives a single
    free body that carries the geom's mass and inertia (what :meth:`GraspScene.object_variant`
    edits). ``condim`` 4 adds torsional friction, which a precision grasp needs to resist the
    object spinning about the contact normal; 6 adds rolling friction too.
    """

    def _build(self, obj: ObjectSpec, condim: int = 4, name: str | None = None):
        if condim not in (3, 4, 6):
            raise ValueError(f"condim={condim}: expected 3, 4 or 6")
        self._obj = obj
        self._mjcf_root = mjcf.RootElement(model=name or obj.name)
        self._geom = self._mjcf_root.worldbody.add(
            "geom", name="geom", type=obj.shape, size=list(obj.size), mass=obj.mass,
            friction=list(obj.friction), rgba=list(obj.rgba), condim=condim)

    @property
    def obj(self) -> ObjectSpec:
        return self._obj

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def geom(self):
        return self._geom
