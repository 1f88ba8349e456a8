"""The synthesizer adapts to the hand: IK length tolerances scaled to the hand's size (the Shadow hand
exactly the configured ones), and a yield table that says which check rejected a grasp type's tries."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from conftest import CONF
from tensorsyn.data import schema
from tensorsyn.data.grasp_ik import IK_CHECKS
from tensorsyn.data.synthesizer import SynthesisConfig, format_report, synthesize
from tensorsyn.data.tolerances import LENGTH_TOLERANCES, ToleranceScaling, hand_measures
from tensorsyn.data.verify import VERIFY_CHECKS
from tensorsyn.data.yields import CHECKS, count_cell_yields, dominant_rejection, type_summary
from tensorsyn.hands import HandSpec
from tests.test_hands import SYNTH_MJCF, synthetic_hand_config, tri  # noqa: F401  (tri: the fixture)


@pytest.fixture(scope="module")
def precision():
    return instantiate(OmegaConf.load(CONF / "datagen.yaml").dataset)


def _scaled_tri(k: float, directory) -> HandSpec:
    """The synthetic hand with every length (body and geom positions, sizes, contact points) times k."""
    scale = lambda m: f'{m[1]}="' + " ".join(repr(k * float(v)) for v in m[2].split()) + '"'  # noqa: E731
    path = directory / f"tri_x{k}.xml"
    path.write_text(re.sub(r'\b(pos|size|fromto)="([^"]*)"', scale, SYNTH_MJCF))
    config = synthetic_hand_config(path)
    config["points"] = {n: {**p, "pos": [k * v for v in p["pos"]]} for n, p in config["points"].items()}
    return HandSpec(**{**config, "name": f"tri_x{k}"})


def test_the_shadow_hand_keeps_exactly_the_configured_tolerances(shadow, precision):
    """The reference is the Shadow hand's own measures: every factor is exactly 1 and the effective IK
    settings are bit-identical to the configured (absolute) ones, so its bundled dataset is unchanged."""
    assert hand_measures(shadow) == precision.tolerance_scaling.reference
    tol = precision.tolerances(shadow)
    assert set(tol.factors) == set(LENGTH_TOLERANCES) and all(f == 1.0 for f in tol.factors.values())
    assert dataclasses.astuple(tol.ik) == dataclasses.astuple(precision.ik)
    absolute = dataclasses.replace(precision, tolerance_scaling=None).tolerances(shadow)
    assert absolute.factors == {} and absolute.ik is precision.ik


def test_a_smaller_hand_gets_proportionally_smaller_length_tolerances(precision, tmp_path):
    full, half = _scaled_tri(1.0, tmp_path), _scaled_tri(0.5, tmp_path)
    m_full, m_half = hand_measures(full), hand_measures(half)
    for name, value in m_half.items():
        assert value == pytest.approx(0.5 * m_full[name], abs=1e-5)  # measures are rounded to 0.01 mm
    t_full, t_half = precision.tolerances(full), precision.tolerances(half)
    reference, measure_of = precision.tolerance_scaling.reference, precision.tolerance_scaling.scale
    for field in LENGTH_TOLERANCES:
        ratio = m_half[measure_of[field]] / reference[measure_of[field]]
        assert getattr(t_half.ik, field) == pytest.approx(ratio * getattr(precision.ik, field), rel=1e-12)
        assert getattr(t_half.ik, field) == pytest.approx(0.5 * getattr(t_full.ik, field), rel=2e-4)
        assert getattr(t_half.ik, field) < getattr(precision.ik, field)  # smaller than the Shadow hand's
    for dimensionless in ("tol_normal", "tol_imbalance"):
        assert getattr(t_half.ik, dimensionless) == getattr(precision.ik, dimensionless)


def test_only_length_tolerances_with_a_reference_scale():
    with pytest.raises(ValueError, match=r"scale.tol_normal: only the IK length tolerances"):
        ToleranceScaling(scale={"tol_normal": "span"})
    with pytest.raises(ValueError, match=r"scale.tol_surface: measure 'palm' has no reference"):
        ToleranceScaling(scale={"tol_surface": "palm"})
    with pytest.raises(ValueError, match=r"reference.span"):
        ToleranceScaling(reference={"span": 0.0})


def test_rejections_are_counted_per_check_physics_only_where_simulated():
    """Three tries of one cell: one fails the surface and normal checks, one passes IK but drifts in
    physics, one fails torque; a physics verdict of a try never simulated is not counted."""
    ik = np.ones((3, len(IK_CHECKS)), bool)
    ik[0, [0, 1]] = False
    ik[2, list(IK_CHECKS).index("torque")] = False
    physics = np.ones((3, len(VERIFY_CHECKS)), bool)
    physics[1, list(VERIFY_CHECKS).index("hold_drift")] = False
    physics[2, :] = False  # not simulated: ignored
    [cell] = count_cell_yields([("pinch", "ball", "any")], np.zeros(3, int), ik, np.array([False, True, False]), physics,
                               np.zeros(0, int), np.zeros(0, bool))
    assert (cell.tried, cell.ik_feasible, cell.simulated, cell.candidates, cell.verified) == (3, 1, 1, 0, 0)
    assert {k: n for k, n in cell.rejected.items() if n} == {"surface": 1, "normal": 1, "torque": 1, "hold_drift": 1}
    assert dominant_rejection([cell]) == ("surface", 1)  # a tie goes to the first check, IK before physics
    summary = type_summary([cell])["pinch"]
    assert summary["main_rejection"] == "surface"
    assert list(summary["rejections"]) == ["surface", "normal", "torque", "hold_drift"]


@pytest.fixture(scope="module")
def tri_run(tri, thesis_objects, grasp_physics):
    config = SynthesisConfig(grasps_per_cell=2, habits=4, objects=["ball_medium"])
    return synthesize(tri, thesis_objects, grasp_physics, config, seed=0, progress=False)


def test_a_type_without_grasps_names_the_check_that_rejected_most_tries(tri_run):
    """On the 4.5 cm ball the synthetic hand forms its two-jaw grip but not the three-jaw one: the
    report names the check that rejected most three-jaw tries, with its (scaled) bound."""
    _, report = tri_run
    summary = type_summary(report.cells)
    assert summary["two_jaw"]["verified"] > 0 and "main_rejection" not in summary["two_jaw"]
    missing = summary["three_jaw"]
    assert missing["verified"] == 0
    totals = {k: sum(c.rejected[k] for c in report.cells if c.grasp_type == "three_jaw") for k in CHECKS}
    assert missing["main_rejection_tries"] == max(totals.values()) > 0
    assert totals[missing["main_rejection"]] == max(totals.values())
    text = format_report(report)
    bound = report.bounds[missing["main_rejection"]]
    assert f"no verified grasp: {missing['main_rejection']} ({bound}) rejected {missing['main_rejection_tries']} of" in text
    assert f"{1000 * report.tolerances.ik.tol_surface:.3f} mm" in report.bounds["surface"]  # the scaled bound


def test_yield_counts_match_the_synthetic_hands_dataset(tri_run, tri):
    td, report = tri_run
    types = schema.decode(td[schema.GRASP_TYPE], tri.grasp_type_names)
    for c in report.cells:
        rows = [i for i, t in enumerate(types) if t == c.grasp_type]
        assert c.candidates == len(rows) and c.verified == int(td[schema.VERIFIED][rows].sum())
        assert c.tried == 4 + (1 if c.verified else 0)  # habits, then grasps_per_cell - 1 repeats of a held habit
        assert sum(c.rejected[k] for k in IK_CHECKS) >= c.tried - c.ik_feasible  # every IK reject has a reason
