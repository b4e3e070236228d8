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
