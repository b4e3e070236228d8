"""Intervals stay inside the range of their quantity and are not drawn from too few episodes."""

import math

import numpy as np
import pytest

from analysis.stats import (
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

    from analysis.stats import one_sample_t_test, paired_t_test, welch_t_test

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
    """Every k of every n to 40, and of 60, 90, 120 and 300 episodes: scipy's binomtest to a relative
    1e-9 (both sum the same outcomes; the tails differ only in how the last bits are summed), or both
    below 1e-250, where scipy's sum underflows to 0 sooner."""
    from scipy import stats as scipy_stats

    from analysis.stats import binomial_test

    for n in [*range(1, 41), 60, 90, 120, 300]:
        for k in range(n + 1):
            expected = scipy_stats.binomtest(k, n, share).pvalue
            assert binomial_test(k, n, share) == pytest.approx(expected, rel=1e-9, abs=1e-250), (k, n)
