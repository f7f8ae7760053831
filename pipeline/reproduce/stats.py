"""Statistics of the reproduction experiment: per-algorithm summaries and tests against IPSO.

* Summary of the final best fitness of the runs of one algorithm: mean, **sample** standard
  deviation (``ddof=1``, the usual reading of "standard deviation of fitness" over 60 runs), median,
  interquartile range (numpy's default linear quantiles), best (minimum), worst (maximum) and the
  collision-free rate (fraction of runs whose best path has ``F_collision == 0``).
* Two-sided Mann-Whitney U test (``scipy.stats.mannwhitneyu``) of the reference (IPSO) against each
  baseline, p-values adjusted for the family of comparisons with Holm's step-down method
  (Holm 1979, "A simple sequentially rejective multiple test procedure", Scand. J. Statist. 6:65-70).
* Effect size: Cliff's delta ``d = P(a > b) - P(a < b)`` for ``a`` the reference and ``b`` the
  baseline (Cliff 1993, Psychol. Bull. 114(3):494-509, doi:10.1037/0033-2909.114.3.494). It equals
  the rank-biserial correlation ``2 U_a / (n_a n_b) - 1``. Fitness is minimized, so ``d < 0`` means
  the reference tends to find *lower* (better) fitness; ``d = -1`` means every reference run beat
  every baseline run. Magnitude labels use the thresholds of Romano et al. (2006): |d| < 0.147
  negligible, < 0.33 small, < 0.474 medium, otherwise large.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps


@dataclass(frozen=True)
class Summary:
    """Summary of the final best fitness over the runs of one algorithm."""

    runs: int
    mean: float
    std: float  # sample standard deviation, ddof = 1
    median: float
    q1: float
    q3: float
    iqr: float
    best: float
    worst: float
    collision_free_rate: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def summarize(fitness: Sequence[float], collision_free: Sequence[bool]) -> Summary:
    """Summary of one algorithm's final fitness values and collision-free flags."""
    values = np.asarray(fitness, dtype=float)
    flags = np.asarray(collision_free, dtype=bool)
    if values.ndim != 1 or values.size == 0:
        raise ValueError("fitness must be a non-empty 1-D sequence")
    if flags.shape != values.shape:
        raise ValueError("collision_free must have one flag per fitness value")
    q1, median, q3 = np.percentile(values, [25.0, 50.0, 75.0])
    std = float(np.std(values, ddof=1)) if values.size > 1 else 0.0
    return Summary(
        runs=int(values.size),
        mean=float(np.mean(values)),
        std=std,
        median=float(median),
        q1=float(q1),
        q3=float(q3),
        iqr=float(q3 - q1),
        best=float(np.min(values)),
        worst=float(np.max(values)),
        collision_free_rate=float(np.mean(flags)),
    )


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm step-down adjusted p-values, in the input order.

    Sorted ascending, the i-th smallest (0-based) of m p-values is multiplied by ``m - i``; a running
    maximum keeps the adjusted values monotone, and they are capped at 1.
    """
    p = np.asarray(p_values, dtype=float)
    m = p.size
    order = np.argsort(p, kind="stable")
    stepped = np.maximum.accumulate((m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(stepped, 1.0)
    return adjusted


def cliffs_delta(a: Sequence[float], b: Sequence[float]) -> float:
    """Cliff's delta ``P(a > b) - P(a < b)`` over all pairs (ties count zero)."""
    x = np.asarray(a, dtype=float)[:, None]
    y = np.asarray(b, dtype=float)[None, :]
    return float(np.mean(np.sign(x - y)))


def effect_magnitude(delta: float) -> str:
    """Romano et al. (2006) label of a Cliff's delta."""
    size = abs(delta)
    if size < 0.147:
        return "negligible"
    if size < 0.33:
        return "small"
    if size < 0.474:
        return "medium"
    return "large"


@dataclass(frozen=True)
class Comparison:
    """The reference algorithm against one other algorithm."""

    reference: str
    other: str
    u_statistic: float  # U of the reference sample (scipy's statistic for the first sample)
    p_value: float  # two-sided, unadjusted
    p_holm: float  # Holm-adjusted over the comparisons of one table
    cliffs_delta: float  # < 0: the reference has lower (better) fitness
    magnitude: str

    def as_dict(self) -> dict[str, float | str]:
        return asdict(self)


def compare_to_reference(samples: Mapping[str, Sequence[float]], reference: str) -> list[Comparison]:
    """Mann-Whitney U of ``reference`` against every other key of ``samples``, Holm-adjusted.

    Comparisons keep the insertion order of ``samples``. Two samples with all values equal give
    p = 1 (scipy returns that too) and delta = 0.
    """
    if reference not in samples:
        raise ValueError(f"reference {reference!r} is not among the samples {list(samples)}")
    ref = np.asarray(samples[reference], dtype=float)
    others = [name for name in samples if name != reference]
    raw = []
    for name in others:
        test = sps.mannwhitneyu(ref, np.asarray(samples[name], dtype=float), alternative="two-sided")
        raw.append((float(test.statistic), float(test.pvalue)))
    adjusted = holm([p for _, p in raw]) if raw else np.array([])
    result = []
    for name, (u, p), p_adj in zip(others, raw, adjusted):
        delta = cliffs_delta(ref, samples[name])
        result.append(Comparison(reference, name, u, p, float(p_adj), delta, effect_magnitude(delta)))
    return result
