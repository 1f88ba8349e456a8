"""Replay equals verification: every bundled grasp, replayed from its stored ``start_posture`` with
its commanded ``posture`` and object pose under the manifest's verification settings, gets its
stored verdict (``verified``, ``directions_held``)."""

import numpy as np
import pytest

from conftest import load_conf
from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.data.verify import GraspVerifier, VerifyConfig


@pytest.mark.slow
def test_every_bundled_grasp_replays_to_its_verdict():
    hand, objects, physics = load_conf("hand", "shadow"), load_conf("objects", "thesis"), load_conf("physics", "grasp")
    td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
    assert manifest["actuator"] == hand.actuator, "the bundled dataset was made with another hand strength"
    names = [o["name"] for o in manifest["objects"]]
    assert [o["mass"] for o in manifest["objects"]] == [objects[n].mass for n in names]
    objs = [objects[names[int(i)]] for i in td[schema.OBJECT_ID]]
    types = schema.decode(td[schema.GRASP_TYPE], manifest["grasp_types"])
    with GraspVerifier(hand, physics, VerifyConfig(**manifest["synthesis"]["verify"])) as verifier:
        r = verifier.verify(objs, types, td[schema.START_POSTURE].double().numpy(), td[schema.POSTURE].double().numpy(),
                            td[schema.POSITION].double().numpy(), td[schema.ROTATION].double().numpy())
    stored = td[schema.VERIFIED].numpy()
    assert stored.any() and not stored.all()  # both verdicts occur, so the comparison can fail
    mismatch = np.flatnonzero(r.held != stored)
    assert len(mismatch) == 0, f"{len(mismatch)} of {len(stored)} grasps replay to another verdict: rows {mismatch[:20]}"
    np.testing.assert_array_equal(r.directions_held, td[schema.DIRECTIONS_HELD].numpy())
    # Verdicts are exact; the end posture of a contact-rich 10 s rollout may differ in the last bits
    # (seen: 3e-6 rad on 2 of 14,160 angles on a fresh clone), far below any posture that matters.
    np.testing.assert_allclose(r.measured_posture, td[schema.CONTACT_POSTURE].double().numpy(), atol=1e-4)
