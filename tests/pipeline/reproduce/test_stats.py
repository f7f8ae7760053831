"""Statistics of the reproduction: summaries, Holm, Mann-Whitney against scipy, Cliff's delta."""

import numpy as np
import pytest
from scipy import stats as sps

from pipeline.reproduce.stats import cliffs_delta, compare_to_reference, effect_magnitude, holm, summarize


def test_holm_matches_hand_worked_example():
    # p sorted: 0.01 (x4 = 0.04), 0.02 (x3 = 0.06), 0.03 (x2 = 0.06), 0.04 (x1 = 0.04 -> running max 0.06)
    adjusted = holm([0.03, 0.01, 0.04, 0.02])
    np.testing.assert_allclose(adjusted, [0.06, 0.04, 0.06, 0.06])


def test_holm_caps_at_one_and_keeps_single_p():
    np.testing.assert_allclose(holm([0.5, 0.6]), [1.0, 1.0])
    np.testing.assert_allclose(holm([0.2]), [0.2])


def test_summary_uses_sample_std_and_counts_collision_free():
    s = summarize([1.0, 2.0, 3.0, 4.0], [True, False, True, True])
    assert s.mean == 2.5
    assert s.std == pytest.approx(np.sqrt(5.0 / 3.0))  # ddof = 1
    assert (s.best, s.worst, s.median) == (1.0, 4.0, 2.5)
    assert (s.q1, s.q3, s.iqr) == (1.75, 3.25, 1.5)
    assert s.collision_free_rate == 0.75


def test_summary_rejects_mismatched_flags():
    with pytest.raises(ValueError):
        summarize([1.0, 2.0], [True])


def test_mann_whitney_matches_scipy_and_holm_is_applied():
    rng = np.random.default_rng(3)
    samples = {"ipso": rng.normal(0, 1, 40), "cpso": rng.normal(0.5, 1, 35), "abc": rng.normal(0.1, 1, 30)}
    result = compare_to_reference(samples, "ipso")
    assert [c.other for c in result] == ["cpso", "abc"]
    raw = [sps.mannwhitneyu(samples["ipso"], samples[c.other], alternative="two-sided") for c in result]
    for c, r in zip(result, raw):
        assert c.u_statistic == pytest.approx(r.statistic)
        assert c.p_value == pytest.approx(r.pvalue)
    np.testing.assert_allclose([c.p_holm for c in result], holm([r.pvalue for r in raw]))


def test_cliffs_delta_sign_and_magnitude_on_separated_samples():
    low, high = np.arange(10.0), np.arange(10.0) + 100.0
    assert cliffs_delta(low, high) == -1.0
    assert cliffs_delta(high, low) == 1.0
    (c,) = compare_to_reference({"ipso": low, "cpso": high}, "ipso")
    assert c.cliffs_delta == -1.0 and c.magnitude == "large"


def test_cliffs_delta_equals_rank_biserial_from_u():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=23), rng.normal(0.3, size=17)
    u = sps.mannwhitneyu(a, b).statistic
    assert cliffs_delta(a, b) == pytest.approx(2 * u / (a.size * b.size) - 1)


def test_identical_samples_give_no_effect():
    (c,) = compare_to_reference({"ipso": [1.0] * 5, "abc": [1.0] * 5}, "ipso")
    assert c.cliffs_delta == 0.0 and c.p_value == 1.0 and effect_magnitude(c.cliffs_delta) == "negligible"
