"""The verdict rule of every results page (tensorsyn/stats.py) and the page it is written into."""

import math

import numpy as np
import pytest

from tensorsyn.results_page import Departure, PagePart, render
from tensorsyn.stats import (HOLDS, clopper_pearson, NOT_ANSWERABLE, REVERSED, UNRESOLVED, judge, judge_seeds, not_answerable,
                             paired_bootstrap, t_interval)


@pytest.mark.parametrize("low, high, expected", [(0.5, 2.0, HOLDS), (-2.0, -0.5, REVERSED), (-0.5, 2.0, UNRESOLVED),
                                                 (0.0, 2.0, UNRESOLVED), (-math.inf, math.inf, UNRESOLVED),
                                                 (math.nan, 1.0, UNRESOLVED)])
def test_a_claim_holds_or_is_reversed_only_when_the_interval_excludes_zero(low, high, expected):
    v = judge("a > b", 1.0, low, high, n=5, unit="seeds")
    assert v.verdict == expected
    assert f"*{expected}*" in v.markdown() and "n 5 seeds" in v.markdown()


def test_not_answerable_names_its_reason():
    v = not_answerable("vMF > NN on the real iCub", "no real iCub here")
    assert v.verdict == NOT_ANSWERABLE and v.markdown().endswith("no real iCub here")


def test_t_interval_over_seeds():
    mean, low, high = t_interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and high - mean == pytest.approx(4.302653 / math.sqrt(3), rel=1e-5)  # t(0.975, 2) * sd / sqrt(n)
    assert t_interval([4.0])[1:] == (-math.inf, math.inf)  # one seed: nothing about seed variance


def test_judge_seeds_pairs_by_seed():
    """A constant per-seed lead holds even when the seeds differ far more than the methods: the pairing removes it."""
    seeds = np.array([10.0, 50.0, 90.0])
    assert judge_seeds("a > b", seeds + 1.0 + np.array([0.1, -0.1, 0.0]), seeds).verdict == HOLDS
    assert judge_seeds("a > b", seeds - 1.0 + np.array([0.1, -0.1, 0.0]), seeds).verdict == REVERSED
    with pytest.raises(ValueError, match="not paired by seed"):
        judge_seeds("a > b", [1.0, 2.0], [1.0])


def test_paired_bootstrap_takes_the_row_as_the_unit():
    """Five perturbed runs of one trajectory are one unit: 3 trajectories x 5 runs give the interval
    of 3 units, wider than 15 independent runs would."""
    a = np.array([[1, 1, 1, 1, 1], [0, 0, 0, 0, 0], [1, 1, 1, 1, 0]], float)
    b = np.zeros_like(a)
    mean, low, high = paired_bootstrap(a, b)
    assert mean == pytest.approx(0.6) and low == pytest.approx(0.0) and high == pytest.approx(1.0)
    flat = paired_bootstrap(a.reshape(-1, 1), b.reshape(-1, 1))
    assert flat[2] - flat[1] < high - low
    with pytest.raises(ValueError, match="paired"):
        paired_bootstrap(a, b[:2])


def test_page_renders_departures_tables_and_verdicts():
    part = PagePart("Table X", tables=[("Success", "| a | b |\n|---|---|\n| 1 | 2 |")],
                    verdicts=[judge("a > b", 1.0, 0.5, 1.5, 3, "seeds")],
                    departures=[Departure("4.2.2", "tangential force angle", "tangential", "controller.release_test=net",
                                          "-3 of 50")], commands=["python launchers/x.py"])
    page = render("Chapter X", "intro", [part])
    assert "| 4.2.2 | tangential force angle | tangential | `controller.release_test=net` | -3 of 50 |" in page
    assert "### Success" in page and "*holds*" in page and "python launchers/x.py" in page
    assert "do not edit by hand" in page


def test_clopper_pearson_is_exact_at_the_ends():
    low, high = clopper_pearson(0, 10)
    assert low == 0.0 and high == pytest.approx(1 - 0.025 ** (1 / 10))  # solves (1 - p)^10 = 0.025
    assert clopper_pearson(10, 10)[1] == 1.0 and math.isnan(clopper_pearson(0, 0)[0])
