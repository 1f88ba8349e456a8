"""Small statistics shared by the experiments' reports."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a rate (sensible at 0 and 1, unlike the normal approximation)."""
    if n == 0:
        return float("nan"), float("nan")
    p = successes / n
    centre, half = (p + z * z / (2 * n)) / (1 + z * z / n), z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(centre - half), float(centre + half)


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    """Exact 95% interval of a rate from ``k`` successes in ``n`` trials (NaN for none)."""
    if n == 0:
        return float("nan"), float("nan")
    ci = stats.binomtest(int(k), int(n)).proportion_ci(0.95, method="exact")
    return float(ci.low), float(ci.high)


def mcnemar_exact(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """Paired comparison of two success vectors on the same trials: (a-only successes, b-only
    successes, exact two-sided McNemar p-value = binomial test of the discordant trials)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    only_a, only_b = int((a & ~b).sum()), int((~a & b).sum())
    p = stats.binomtest(only_a, only_a + only_b, 0.5).pvalue if only_a + only_b else 1.0
    return only_a, only_b, float(p)


def t_interval(values, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and two-sided t interval of independent values (e.g. one per training seed).
    One value gives an unbounded interval: a single seed says nothing about seed variance."""
    x = np.asarray(values, float)
    if x.size == 0:
        return float("nan"), float("nan"), float("nan")
    mean = float(x.mean())
    if x.size < 2:
        return mean, float("-inf"), float("inf")
    half = float(stats.t.ppf(0.5 + confidence / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    return mean, mean - half, mean + half


def paired_bootstrap(a, b, n_boot: int = 10_000, seed: int = 0, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean of ``a - b`` over paired independent units (rows: a trajectory, a seed) with a
    percentile bootstrap interval that resamples the units. Extra axes are averaged within a unit
    first, so repeated perturbed runs of one trajectory are never counted as independent."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"paired_bootstrap: a {a.shape} and b {b.shape} must be non-empty and paired")
    d = (a - b).reshape(len(a), -1).mean(axis=1)
    idx = np.random.default_rng(seed).integers(0, len(d), size=(n_boot, len(d)))
    boot = d[idx].mean(axis=1)
    tail = (1 - confidence) / 2 * 100
    return float(d.mean()), float(np.percentile(boot, tail)), float(np.percentile(boot, 100 - tail))


HOLDS, REVERSED, UNRESOLVED, NOT_ANSWERABLE = "holds", "reversed", "unresolved", "not answerable here"


@dataclass(frozen=True)
class Verdict:
    """A thesis claim judged by one rule: *holds* or *reversed* only when the 95% interval of the
    claimed difference excludes 0, else *unresolved*; *not answerable here* carries the reason."""

    claim: str
    verdict: str
    estimate: float = float("nan")
    low: float = float("nan")
    high: float = float("nan")
    n: int = 0
    unit: str = ""
    reason: str = ""

    def markdown(self, fmt: str = ".1f") -> str:
        if self.verdict == NOT_ANSWERABLE:
            return f"- **{self.claim}**: *{self.verdict}*: {self.reason}"
        extra = f"; {self.reason}" if self.reason else ""
        return (f"- **{self.claim}**: *{self.verdict}* ({self.estimate:{fmt}} [{self.low:{fmt}}, {self.high:{fmt}}], "
                f"n {self.n} {self.unit}{extra})")


def judge(claim: str, estimate: float, low: float, high: float, n: int, unit: str, reason: str = "") -> Verdict:
    """The verdict rule on an interval of (claimed-better minus claimed-worse): above 0 holds,
    below 0 reversed, covering 0 (or not finite) unresolved."""
    if not (np.isfinite(low) and np.isfinite(high)) or low <= 0 <= high:
        kind = UNRESOLVED
    else:
        kind = HOLDS if low > 0 else REVERSED
    return Verdict(claim, kind, float(estimate), float(low), float(high), int(n), unit, reason)


def judge_seeds(claim: str, better, worse, unit: str = "training seeds", reason: str = "") -> Verdict:
    """Claim "better > worse" from per-seed values paired by seed: t interval of the differences."""
    better, worse = np.asarray(better, float), np.asarray(worse, float)
    if better.shape != worse.shape:
        raise ValueError(f"judge_seeds({claim!r}): {better.shape} and {worse.shape} values are not paired by seed")
    mean, low, high = t_interval(better - worse)
    return judge(claim, mean, low, high, len(better), unit, reason)


def not_answerable(claim: str, reason: str) -> Verdict:
    return Verdict(claim, NOT_ANSWERABLE, reason=reason)
