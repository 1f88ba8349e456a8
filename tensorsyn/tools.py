"""Tool objects for task-oriented grasping (thesis 6.2): hammer, flashlight, light bulb from primitives.

ContactPose's meshes are not here, so each tool is two primitive parts in its own frame (long axis
+x, z up), each part naming the post-grasp intent humans mostly grasp it for. The same description
feeds the procedural demonstrations (:mod:`tensorsyn.data.demonstrations`) and the composer props
(:mod:`tasks.tools`), so the human grasp targets and the simulated object cannot disagree.
Variants (Table 6.4's unseen objects) rescale the parts of a category's training tool.
"""

from __future__ import annotations

from dataclasses import dataclass

CATEGORIES = ("hammer", "flashlight", "bulb")
INTENTS = ("use", "handoff")
SHAPES = ("cylinder", "box", "sphere", "capsule")


@dataclass(frozen=True)
class ToolPart:
    """One primitive: ``shape`` with MuJoCo ``size`` (half-sizes / radius, half-length), placed at
    ``pos`` with its long axis along the tool's x (cylinders and capsules are rotated onto x)."""

    name: str
    shape: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    intent: str                         # the intent humans mostly grasp this part for
    mass: float

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"tool part {self.name!r}: shape={self.shape!r}, expected one of {SHAPES}")
        if self.intent not in INTENTS:
            raise ValueError(f"tool part {self.name!r}: intent={self.intent!r}, expected one of {INTENTS}")

    @property
    def radius(self) -> float:
        """Half-width across the long axis (what a hand closes around)."""
        return float(self.size[0] if self.shape != "box" else max(self.size[1], self.size[2]))

    @property
    def half_length(self) -> float:
        """Half-extent along the tool's x axis."""
        if self.shape == "sphere":
            return float(self.size[0])
        return float(self.size[0] if self.shape == "box" else self.size[1])

    @property
    def half_height(self) -> float:
        """Half-extent along z when the tool lies flat."""
        return float(self.size[2] if self.shape == "box" else self.size[0])


@dataclass(frozen=True)
class ToolSpec:
    """A tool: its category, parts and colour. ``rest_height`` puts its lowest point on z = 0."""

    name: str
    category: str
    parts: tuple[ToolPart, ...]
    rgba: tuple[float, float, float, float] = (0.7, 0.5, 0.3, 1.0)
    friction: tuple[float, float, float] = (1.0, 0.01, 0.001)

    def __post_init__(self):
        if self.category not in CATEGORIES:
            raise ValueError(f"tool {self.name!r}: category={self.category!r}, expected one of {CATEGORIES}")
        if {p.intent for p in self.parts} != set(INTENTS):
            raise ValueError(f"tool {self.name!r}: needs one part per intent {INTENTS}")

    @property
    def rest_height(self) -> float:
        return max(p.half_height for p in self.parts)

    @property
    def mass(self) -> float:
        return sum(p.mass for p in self.parts)

    def part_for(self, intent: str) -> ToolPart:
        return next(p for p in self.parts if p.intent == intent)

    def category_index(self) -> int:
        return CATEGORIES.index(self.category)


def _hammer(handle_r=0.014, handle_hl=0.10, head=(0.02, 0.045, 0.03), name="hammer") -> ToolSpec:
    return ToolSpec(name, "hammer", (
        ToolPart("handle", "capsule", (handle_r, handle_hl), (0.0, 0.0, 0.0), "use", 0.08),
        ToolPart("head", "box", tuple(head), (handle_hl + head[0], 0.0, 0.0), "handoff", 0.12),
    ), rgba=(0.55, 0.35, 0.2, 1.0))


def _flashlight(body_r=0.018, body_hl=0.08, head_r=0.026, head_hl=0.025, name="flashlight") -> ToolSpec:
    return ToolSpec(name, "flashlight", (
        ToolPart("body", "cylinder", (body_r, body_hl), (0.0, 0.0, 0.0), "use", 0.1),
        ToolPart("head", "cylinder", (head_r, head_hl), (body_hl + head_hl, 0.0, 0.0), "handoff", 0.05),
    ), rgba=(0.2, 0.25, 0.3, 1.0))


def _bulb(bulb_r=0.03, base_r=0.013, base_hl=0.022, name="bulb") -> ToolSpec:
    return ToolSpec(name, "bulb", (
        ToolPart("bulb", "sphere", (bulb_r,), (bulb_r, 0.0, 0.0), "use", 0.04),
        ToolPart("base", "cylinder", (base_r, base_hl), (-base_hl + 0.004, 0.0, 0.0), "handoff", 0.02),
    ), rgba=(0.9, 0.9, 0.75, 1.0))


_BUILDERS = {"hammer": _hammer, "flashlight": _flashlight, "bulb": _bulb}

# Three unseen shapes per category (Table 6.4): longer / shorter / thicker parts than the training tool.
_VARIANTS = {
    "hammer": [dict(handle_r=0.012, handle_hl=0.12, head=(0.018, 0.06, 0.018)),
               dict(handle_r=0.016, handle_hl=0.085, head=(0.025, 0.04, 0.022)),
               dict(handle_r=0.013, handle_hl=0.11, head=(0.015, 0.055, 0.025))],
    "flashlight": [dict(body_r=0.016, body_hl=0.09, head_r=0.022),
                   dict(body_r=0.02, body_hl=0.07, head_r=0.03, head_hl=0.02),
                   dict(body_r=0.015, body_hl=0.1, head_r=0.024, head_hl=0.03)],
    "bulb": [dict(bulb_r=0.034, base_r=0.014),
             dict(bulb_r=0.026, base_r=0.011, base_hl=0.018),
             dict(bulb_r=0.032, base_r=0.015, base_hl=0.026)],
}


def tool(name: str) -> ToolSpec:
    """A tool by name: ``hammer``, ``flashlight``, ``bulb`` (training tools) or ``<category>_<1..3>``."""
    category, _, index = name.partition("_")
    if category not in _BUILDERS or (index and index not in ("1", "2", "3")):
        raise KeyError(f"tool {name!r}: expected one of {list(CATEGORIES)} or <category>_<1|2|3>")
    kwargs = _VARIANTS[category][int(index) - 1] if index else {}
    return _BUILDERS[category](**kwargs, name=name)


def variants(category: str) -> list[ToolSpec]:
    """The three unseen variants of ``category``."""
    return [tool(f"{category}_{i}") for i in (1, 2, 3)]


