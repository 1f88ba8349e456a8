"""Grasp-IK tolerances scaled to the hand's size, with the Shadow hand as the reference.

The IK tolerances in metres (``dataset.ik``) were tuned on the Shadow hand; a hand with wider
fingers or a larger span places its pads less precisely at the same absolute bound. Each scaled
tolerance names the size measure it follows (``tolerance_scaling.scale``) and is multiplied by the
hand's measure over the reference's (``tolerance_scaling.reference``, the Shadow hand's own measures,
so its factors are exactly 1 and its tolerances exactly the configured ones). Dimensionless
tolerances (``tol_normal``, ``tol_imbalance``) have no size and cannot be scaled.

Measures (metres, rounded to :data:`RESOLUTION`, so the last bits of a machine's trigonometry cannot
move the reference's factor off 1):

- ``finger_width``: the median radius of the collision geoms that carry the fingertip pads
  (``pads`` -> ``points`` -> ``geom`` in ``conf/hand/<hand>.yaml``; a box counts its smallest half-size);
- ``span``: the distance between the two ``grasp_size_tips`` (thumb and index) at the open pose,
  every joint at the value of its range nearest zero (the MJCF's zero pose; an open hand for the
  shipped hands).
"""

from __future__ import annotations

import dataclasses
import statistics
from dataclasses import dataclass, field

import torch

from tensorsyn.data.grasp_ik import IKConfig
from tensorsyn.hands import HandKinematics, HandSpec, hand_model
from tensorsyn.hands.mjcf import joint_limits

RESOLUTION_DIGITS = 5  # measures are rounded to 10 micrometres
RESOLUTION = 10.0 ** -RESOLUTION_DIGITS
MEASURES = ("finger_width", "span")
LENGTH_TOLERANCES = ("tol_surface", "tol_penetration", "contact_slack", "squeeze", "tol_torque")  # IKConfig fields in m


def _pad_radius(model, geom: int, hand: HandSpec, point: str) -> float:
    import mujoco

    kind, size = int(model.geom_type[geom]), model.geom_size[geom]
    if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        return float(size[0])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return float(min(size))
    raise ValueError(f"hand {hand.name!r}: the pad point {point!r} (conf/hand/{hand.name}.yaml) lies on a geom of type "
                     f"{mujoco.mjtGeom(kind).name}; finger_width needs a capsule, sphere, cylinder or box")


def hand_measures(hand: HandSpec) -> dict[str, float]:
    """The hand's size measures (metres, see the module docstring)."""
    import mujoco

    model = hand_model(hand)
    radii = []
    for point in hand.pads.values():
        geom = hand.contact_points[point].geom
        radii.append(_pad_radius(model, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom), hand, point))
    limits = joint_limits(hand).double()
    open_pose = hand.apply_coupling(torch.zeros(1, hand.n_joints, dtype=torch.float64).clamp(limits[:, 0], limits[:, 1]))
    span = float(HandKinematics(hand).grasp_size(open_pose)[0])
    return {"finger_width": round(statistics.median(radii), RESOLUTION_DIGITS), "span": round(span, RESOLUTION_DIGITS)}


@dataclass
class ToleranceScaling:
    """``reference``: the reference hand's measures (m); ``scale``: IK tolerance -> the measure it follows.
    The defaults are the shipped ``dataset:`` of ``conf/datagen.yaml`` (the Shadow hand's measures)."""

    reference: dict[str, float] = field(default_factory=lambda: {"finger_width": 0.00705, "span": 0.11672})
    scale: dict[str, str] = field(default_factory=lambda: {"tol_surface": "finger_width", "tol_penetration": "finger_width",
                                                           "contact_slack": "finger_width", "squeeze": "finger_width",
                                                           "tol_torque": "span"})

    def __post_init__(self) -> None:
        self.reference = {str(k): float(v) for k, v in dict(self.reference).items()}
        self.scale = {str(k): str(v) for k, v in dict(self.scale).items()}
        for name, value in self.reference.items():
            if name not in MEASURES or not value > 0:
                raise ValueError(f"dataset.tolerance_scaling.reference.{name}: expected a measure of {list(MEASURES)} > 0 m, "
                                 f"got {value}")
        for tol, measure in self.scale.items():
            if tol not in LENGTH_TOLERANCES:
                raise ValueError(f"dataset.tolerance_scaling.scale.{tol}: only the IK length tolerances "
                                 f"{list(LENGTH_TOLERANCES)} scale with the hand's size")
            if measure not in self.reference:
                raise ValueError(f"dataset.tolerance_scaling.scale.{tol}: measure {measure!r} has no reference value "
                                 f"(dataset.tolerance_scaling.reference has {sorted(self.reference)})")


@dataclass
class EffectiveTolerances:
    """What a hand gets: its measures, the factor of each scaled tolerance, and the IK settings used."""

    hand: str
    measures: dict[str, float]
    scaling: ToleranceScaling | None
    factors: dict[str, float]  # IK field -> factor (empty: no scaling)
    ik: IKConfig

    def manifest(self) -> dict:
        return {"measures": self.measures, "factors": self.factors,
                "ik": {k: getattr(self.ik, k) for k in LENGTH_TOLERANCES}}

    def describe(self) -> str:
        """One paragraph for the start of a datagen run: the hand's measures, factors and tolerances."""
        ref = {} if self.scaling is None else self.scaling.reference
        measures = ", ".join(f"{m} {1000 * v:.2f} mm" + (f" (reference {1000 * ref[m]:.2f} mm)" if m in ref else "")
                             for m, v in self.measures.items())
        how = "absolute (tolerance_scaling: null)" if self.scaling is None else "scaled to the hand's size"
        lines = [f"IK tolerances for hand {self.hand}, {how}; {measures}:"]
        lines += [f"  {t:16s} {1000 * getattr(self.ik, t):.3f} mm"
                  + (f"  (x{self.factors[t]:.4f}, by {self.scaling.scale[t]})" if t in self.factors else "")
                  for t in LENGTH_TOLERANCES]
        lines.append(f"  tol_normal {self.ik.tol_normal}, tol_imbalance {self.ik.tol_imbalance} (dimensionless, not scaled)")
        return "\n".join(lines)


def effective_tolerances(hand: HandSpec, ik: IKConfig, scaling: ToleranceScaling | None) -> EffectiveTolerances:
    """``ik`` with its length tolerances scaled to ``hand`` (``scaling`` None: unchanged)."""
    measures = hand_measures(hand)
    if scaling is None:
        return EffectiveTolerances(hand.name, measures, None, {}, ik)
    ratio = {m: measures[m] / ref for m, ref in scaling.reference.items()}
    factors = {tol: ratio[m] for tol, m in scaling.scale.items()}
    return EffectiveTolerances(hand.name, measures, scaling, factors,
                               dataclasses.replace(ik, **{t: getattr(ik, t) * f for t, f in factors.items()}))
