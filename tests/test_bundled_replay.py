"""Replay equals verification: every bundled grasp, replayed from its stored ``start_posture`` with
its commanded ``posture`` and object pose under the manifest's verification settings, gets its
stored verdict (``verified``, ``directions_held``) and starts no deeper than the pre-check's bound.

What holds on every machine and what on one only (docs/simulation.md, "Reproducibility"): MuJoCo's
floating point differs in the last bits between CPUs, and a contact-rich 4-16 s rollout amplifies
them in the end posture of a few grasps, never in a verdict. So verdicts, directions held and the
start state (no simulation yet) are asserted exactly, end postures within a spread measured two ways:
- on this machine (``tests/benchmarks/replay_spread.py 1e-9 1``): the stored postures replay to 6e-8 rad
  (their float32 rounding), and a last-bits change of the start state or of gravity moves no angle
  more than 6e-6 rad and no verdict;
- across machines (a fresh clone on another CPU of the same kind, precision-synth-4): 58 of 11,976
  angles (0.5%), in 13 grasps, differed by more than 1e-4 rad, by at most 0.022 rad; no verdict.
So at most ``FAR_SHARE`` of the angles may leave ``NEAR`` and none ``END_POSTURE_SPREAD``, about
twice what another CPU showed: different arithmetic moves a few contact events, not the grasp."""

import numpy as np
import pytest

from conftest import load_conf
from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.data.verify import GraspVerifier, VerifyConfig

NEAR, FAR_SHARE, END_POSTURE_SPREAD = 1e-4, 0.02, 0.05  # rad, fraction of angles, rad (the module docstring)


@pytest.mark.slow
def test_every_bundled_grasp_replays_to_its_verdict():
    hand, objects, physics = load_conf("hand", "shadow"), load_conf("objects", "thesis"), load_conf("physics", "grasp")
    td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
    assert manifest["actuator"] == hand.actuator, "the bundled dataset was made with another hand strength"
    names = [o["name"] for o in manifest["objects"]]
    assert [o["mass"] for o in manifest["objects"]] == [objects[n].mass for n in names]
    objs = [objects[names[int(i)]] for i in td[schema.OBJECT_ID]]
    types = schema.decode(td[schema.GRASP_TYPE], manifest["grasp_types"])
    config = VerifyConfig(**manifest["synthesis"]["verify"])
    with GraspVerifier(hand, physics, config) as verifier:
        r = verifier.verify(objs, types, td[schema.START_POSTURE].double().numpy(), td[schema.POSTURE].double().numpy(),
                            td[schema.POSITION].double().numpy(), td[schema.ROTATION].double().numpy())
    stored = td[schema.VERIFIED].numpy()
    assert stored.any() and not stored.all()  # both verdicts occur, so the comparison can fail
    mismatch = np.flatnonzero(r.held != stored)
    assert len(mismatch) == 0, f"{len(mismatch)} of {len(stored)} grasps replay to another verdict: rows {mismatch[:20]}"
    np.testing.assert_array_equal(r.directions_held, td[schema.DIRECTIONS_HELD].numpy())
    # The start state is set, not simulated: its penetration is the same everywhere, and within the bound.
    np.testing.assert_allclose(r.penetration, td[schema.START_PENETRATION].double().numpy(), atol=1e-6)
    assert r.penetration.max() <= config.max_penetration == 0.01
    deviation = np.abs(r.measured_posture - td[schema.CONTACT_POSTURE].double().numpy())
    assert (deviation > NEAR).mean() <= FAR_SHARE, f"{int((deviation > NEAR).sum())} of {deviation.size} end-posture angles are > {NEAR} rad off"
    worst = np.unravel_index(deviation.argmax(), deviation.shape)
    assert deviation.max() <= END_POSTURE_SPREAD, (
        f"end posture of grasp {worst[0]}, joint {hand.joints[worst[1]]} is {deviation.max():.3g} rad from the stored "
        f"contact_posture (allowed {END_POSTURE_SPREAD} rad, the measured spread)")
