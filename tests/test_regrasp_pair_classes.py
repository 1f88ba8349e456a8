"""The regrasp report's success by pair class: classes, intervals, the paired test against joint
(the trajectory, not the execution, is the unit)."""

import numpy as np

from tensorsyn.regrasp.grasps import thumb_opposed
from tensorsyn.regrasp.report import pair_class, pair_class_table, paired_pairs
from tensorsyn.stats import paired_bootstrap, wilson_interval


def test_thumb_opposition_of_the_shadow_types(shadow):
    assert not thumb_opposed(shadow, "adduction_grip")  # between index and middle finger
    assert all(thumb_opposed(shadow, t) for t in shadow.grasp_type_names if t != "adduction_grip")


def test_pair_classes_and_paired_counts():
    pairs = np.array([(0, 1), (0, 2), (2, 1)])  # same type; twice with the no-thumb grasp 2
    rows = [(v, p, *pairs[p], r) for v in range(2) for p in range(3) for r in range(4)]
    v, p, s, g, r = map(np.array, zip(*rows))
    success = np.where(v == 0, p != 2, r < 2)  # variant 0 wins pairs 0-1, loses pair 2; joint half of the runs
    res = {"variant": v, "pair": p, "start": s, "goal": g, "run": r, "excluded": np.zeros(len(v), bool),
           "success": success, "variants": np.array(["cvae", "joint"]), "pairs": pairs,
           "grasp_type": np.array(["tripod", "tripod", "adduction_grip"]), "thumb_opposed": np.array([True, True, False])}
    np.testing.assert_array_equal(pair_class(res)[:12], [0] * 4 + [2] * 4 + [2] * 4)
    table = pair_class_table(res)
    assert "| cvae | 100.0% [51.0, 100.0] (n=4) | - | 50.0%" in table
    # the trajectory is the unit: per-pair rates cvae (1, 1, 0) vs joint (0.5, 0.5, 0.5), 4 runs averaged in each
    d, lo, hi = paired_bootstrap([100, 100, 0], [50, 50, 50])
    assert abs(d - 50 / 3) < 1e-9 and -50 <= lo < d < hi <= 50
    assert f"| {d:+.1f} [{lo:+.1f}, {hi:+.1f}] (n=3 pairs) |" in table
    d, lo, hi, n = paired_pairs(res, 0, 1)
    assert n == 3 and abs(d - 50 / 3) < 1e-9
    lo, hi = wilson_interval(0, 10)
    assert abs(lo) < 1e-12 and 0.25 < hi < 0.35  # sensible at a zero count (Wilson: 0.278)
