"""Intervals stay inside the range of their quantity and are not drawn from too few episodes."""

import math

import numpy as np
import pytest

from museum.analysis.stats import (
    MIN_EPISODES,
    difference_interval,
    fmt_interval,
    mean_interval,
    share_interval,
    wilson,
)


def test_wilson_by_hand():
    p, lo, hi = wilson(3, 10)  # Wilson (1927): 0.3 of 10 -> [0.1078, 0.6032]
    assert p == 0.3 and lo == pytest.approx(0.10779, abs=1e-5) and hi == pytest.approx(0.60322, abs=1e-5)
    assert wilson(0, 2)[1] == 0.0 and wilson(2, 2)[2] == 1.0
    assert all(math.isnan(v) for v in wilson(0, 0))


def test_no_interval_below_the_minimum():
    assert math.isnan(mean_interval([10.0, 90.0])[1])
    assert math.isnan(share_interval([True] * (MIN_EPISODES - 1))[1])
    assert fmt_interval(*mean_interval([71.2, 71.2]), 2) == "71.2 (n=2, too few for an interval)"


def test_bootstrap_stays_in_the_values_range_and_repeats():
    v = np.array([0.0, 0.0, 0.0, 100.0, 100.0, 3.0])
    m, lo, hi = mean_interval(v)
    assert 0.0 <= lo <= m <= hi <= 100.0
    assert mean_interval(v) == (m, lo, hi)  # fixed seed: the same logs give the same report
    assert mean_interval([5.0] * 8) == (5.0, 5.0, 5.0)


def test_difference_interval_covers_a_clear_gap():
    gap, lo, hi = difference_interval([3.0, 3.1, 2.9, 3.0, 3.2], [1.0, 1.1, 0.9, 1.0, 1.0])
    assert gap == pytest.approx(2.04) and 1.8 < lo < gap < hi < 2.3


SAMPLES = [
    (np.r_[1.0, 2.0, 4.0], np.r_[2.0, 7.0, 8.0, 9.0]),
    (np.full(30, 100.0), np.r_[np.full(29, 100.0), 95.0]),  # one constant sample (every episode 100%)
    (np.r_[3.0, 3.0], np.r_[1.0, 5.0]),
    (np.linspace(0, 1, 50), np.linspace(10, 11, 50)),  # far apart: p below 1e-60
]


def _random_samples(count: int):
    rng = np.random.default_rng(11)
    for _ in range(count):
        na, nb = rng.integers(2, 60, 2)
        a = rng.normal(rng.uniform(-5, 5), rng.uniform(0.01, 30), na)
        b = rng.normal(rng.uniform(-5, 5), rng.uniform(0.01, 30), nb)
        yield a.round(int(rng.integers(0, 4))), b.round(int(rng.integers(0, 4)))  # ties, as percentages have


def _quiet(test, *args, **kw) -> float:
    """scipy.stats' p, without its warning on a constant sample (the report's callers silence it too)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(test(*args, **kw).pvalue)


def test_t_tests_give_scipys_p_values():
    """Welch's, the one-sample and the paired t-test on scipy.special's t distribution: scipy.stats' p to
    a relative 1e-10, from p near 1 to p below 1e-30, on hand-made and random samples."""
    from scipy import stats as scipy_stats

    from museum.analysis.stats import one_sample_t_test, paired_t_test, welch_t_test

    smallest = 1.0
    for a, b in [*SAMPLES, *_random_samples(400)]:
        expected = _quiet(scipy_stats.ttest_ind, a, b, equal_var=False)
        assert welch_t_test(a, b) == pytest.approx(expected, rel=1e-10, abs=1e-300)
        for bound in (0.0, float(a.mean()) + 0.5, 90.0):
            assert one_sample_t_test(a, bound) == pytest.approx(
                _quiet(scipy_stats.ttest_1samp, a, bound), rel=1e-10, abs=1e-300
            )
        m = min(a.size, b.size)
        assert paired_t_test(a[:m], b[:m]) == pytest.approx(
            _quiet(scipy_stats.ttest_rel, a[:m], b[:m]), rel=1e-10, abs=1e-300
        )
        smallest = min(smallest, expected)
    assert smallest < 1e-30  # the tails were tried


@pytest.mark.parametrize("share", [0.5, 0.8, 0.95, 0.05, 1 / 3, 0.1, 0.0, 1.0])
def test_binomial_test_gives_scipys_p_value_at_every_outcome(share):
    """Every k of every n to 40, and of 60, 90, 120 and 300 episodes, and every 41st of 1,600 (where the
    binomial coefficient alone overflows): scipy's binomtest to a relative 1e-9 (both sum the same outcomes; the tails differ only in how the last bits are summed), or both
    below 1e-250, where scipy's sum underflows to 0 sooner."""
    from scipy import stats as scipy_stats

    from museum.analysis.stats import binomial_test

    for n in [*range(1, 41), 60, 90, 120, 300, 1600]:
        for k in range(0, n + 1, 1 if n <= 300 else 41):
            expected = scipy_stats.binomtest(k, n, share).pvalue
            assert binomial_test(k, n, share) == pytest.approx(expected, rel=1e-9, abs=1e-250), (k, n)


def test_the_difference_of_two_shares_is_newcombes_interval_by_hand():
    """Newcombe (1998), Stat. Med. 17:873, Table II, method 10: 56/70 - 48/80 = 0.2000, 95% CI 0.0524 to
    0.3339."""
    from museum.analysis.stats import share_difference_interval, share_difference_test

    a, b = np.arange(70) < 56, np.arange(80) < 48
    gap, low, high = share_difference_interval(a, b)
    assert gap == pytest.approx(0.2) and low == pytest.approx(0.0524, abs=5e-5)
    assert high == pytest.approx(0.3339, abs=5e-5)
    se = np.sqrt(0.8 * 0.2 / 70 + 0.6 * 0.4 / 80)  # the unpooled z-test of the difference = 0.1
    assert share_difference_test(a, b, 0.1) == pytest.approx(2 * scipy_norm_sf(0.1 / se))


def scipy_norm_sf(z: float) -> float:
    from scipy import stats as scipy_stats

    return float(scipy_stats.norm.sf(z))


def test_intervals_take_the_level_they_are_asked_for_and_95_percent_otherwise():
    from museum.analysis.stats import confidence, level, mean_interval, wilson

    assert level() == 0.95
    p, low, high = wilson(30, 100)
    with confidence(0.99):
        assert level() == 0.99
        p99, low99, high99 = wilson(30, 100)
        _, m_low, m_high = mean_interval(np.arange(40.0))
    assert level() == 0.95 and p99 == p and low99 < low and high99 > high
    z = 2.5758293035489  # two-sided 99%: the Wilson interval by hand
    centre, half = (
        (0.3 + z * z / 200) / (1 + z * z / 100),
        z * np.sqrt(0.21 / 100 + z * z / 40000) / (1 + z * z / 100),
    )
    assert (low99, high99) == pytest.approx((centre - half, centre + half), rel=1e-12)
    _, b_low, b_high = mean_interval(np.arange(40.0))
    assert m_low < b_low and m_high > b_high  # the bootstrap's percentiles widen with the level
