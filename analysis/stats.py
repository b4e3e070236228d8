"""Intervals the report draws: they stay inside the range of their quantity, and are not drawn at all
when there are too few episodes to say anything.

- a share of episodes (tracker is robot 0, equal weights): Wilson score interval, always within [0, 1];
- a mean of per-episode values (waste %, busy robots, weight differences): percentile bootstrap, which
  stays within the range of the values themselves (so a percentage stays within 0-100), with a fixed
  seed so the same logs give the same report bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

MIN_EPISODES = 5
"""fewer episodes than this give no interval: the report says 'too few for an interval' instead"""
BOOTSTRAP = 4000
"""bootstrap resamples per interval"""
Z95 = 1.959963984540054


def wilson(successes: int, n: int) -> tuple[float, float, float]:
    """(share, low, high) of a 95% Wilson score interval; NaNs when n = 0."""
    if n <= 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    z2 = Z95 * Z95
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return p, max(0.0, centre - half), min(1.0, centre + half)


def share_interval(flags) -> tuple[float, float, float]:
    """(share, low, high) of boolean flags, Wilson; no interval below MIN_EPISODES."""
    f = np.asarray(flags, dtype=bool)
    p, lo, hi = wilson(int(f.sum()), f.size)
    if f.size < MIN_EPISODES:
        return p, math.nan, math.nan
    return p, lo, hi


def _bootstrap_means(v: np.ndarray, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return v[rng.integers(0, v.size, size=(BOOTSTRAP, v.size))].mean(axis=1)


def mean_interval(values) -> tuple[float, float, float]:
    """(mean, low, high): 95% percentile-bootstrap interval of the mean; no interval below MIN_EPISODES."""
    v = np.asarray(values, dtype=float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(v.mean())
    if v.size < MIN_EPISODES:
        return mean, math.nan, math.nan
    if float(v.min()) == float(v.max()):
        return mean, mean, mean
    lo, hi = np.percentile(_bootstrap_means(v), [2.5, 97.5])
    return mean, min(float(lo), mean), max(float(hi), mean)


def difference_interval(a, b) -> tuple[float, float, float]:
    """(mean(a) - mean(b), low, high) for two independent samples, bootstrap; none below MIN_EPISODES each."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    gap = float(a.mean() - b.mean()) if a.size and b.size else math.nan
    if min(a.size, b.size) < MIN_EPISODES:
        return gap, math.nan, math.nan
    diffs = _bootstrap_means(a, 1) - _bootstrap_means(b, 2)
    lo, hi = np.percentile(diffs, [2.5, 97.5])
    return gap, min(float(lo), gap), max(float(hi), gap)


def has_interval(low: float) -> bool:
    return not math.isnan(low)


def fmt_interval(mean: float, low: float, high: float, n: int, digits: int = 1, scale: float = 1.0) -> str:
    """'14.9 [12.1, 17.8]', or '71.2 (n=2, too few for an interval)'."""
    if math.isnan(mean):
        return "no data"
    m = f"{scale * mean:.{digits}f}"
    if not has_interval(low):
        return f"{m} (n={n}, too few for an interval)"
    return f"{m} [{scale * low:.{digits}f}, {scale * high:.{digits}f}]"


def error_bars(stats: list[tuple[float, float, float]]) -> np.ndarray:
    """Asymmetric matplotlib ``yerr`` (2, k) from (mean, low, high); 0 where there is no interval."""
    lows = [m - lo if has_interval(lo) else 0.0 for m, lo, _ in stats]
    highs = [hi - m if has_interval(lo) else 0.0 for m, lo, hi in stats]
    return np.maximum(0.0, np.array([lows, highs], dtype=float))
