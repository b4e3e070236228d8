"""Intervals the report draws: they stay inside the range of their quantity, and are not drawn at all
when there are too few episodes to say anything.

- a share of episodes (tracker is robot 0, equal weights): Wilson score interval, always within [0, 1];
- a mean of per-episode values (waste %, busy robots, weight differences): percentile bootstrap, which
  stays within the range of the values themselves (so a percentage stays within 0-100), with a fixed
  seed so the same logs give the same report bit for bit.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from collections.abc import Iterator

import numpy as np

MIN_EPISODES = 5
"""fewer episodes than this give no interval: the report says 'too few for an interval' instead"""
BOOTSTRAP = 4000
"""bootstrap resamples per interval"""
Z95 = 1.959963984540054
_LEVEL = contextvars.ContextVar("confidence", default=0.95)


@contextlib.contextmanager
def confidence(level: float) -> Iterator[None]:
    """Intervals at ``level`` instead of 95% within the block (a group-sequential protocol's corrected
    level: ``analysis.claims.look_level``)."""
    token = _LEVEL.set(level)
    try:
        yield
    finally:
        _LEVEL.reset(token)


def level() -> float:
    """The confidence level intervals are computed at (95% unless ``confidence`` says otherwise)."""
    return _LEVEL.get()


def z_two_sided() -> float:
    """z of a two-sided interval at ``level()``: 1.96 at 95%."""
    if level() == 0.95:
        return Z95
    from scipy.special import ndtri

    return float(ndtri(1 - (1 - level()) / 2))


def _percentiles() -> list[float]:
    tail = 100 * (1 - level()) / 2
    return [tail, 100 - tail]


def wilson(successes: int, n: int) -> tuple[float, float, float]:
    """(share, low, high) of a Wilson score interval at ``level()``; NaNs when n = 0."""
    if n <= 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    z = z_two_sided()
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return p, max(0.0, centre - half), min(1.0, centre + half)


def share_interval(flags) -> tuple[float, float, float]:
    """(share, low, high) of boolean flags, Wilson; no interval below MIN_EPISODES."""
    f = np.asarray(flags, dtype=bool)
    p, lo, hi = wilson(int(f.sum()), f.size)
    if f.size < MIN_EPISODES:
        return p, math.nan, math.nan
    return p, lo, hi


def share_difference_interval(a, b) -> tuple[float, float, float]:
    """(share(a) - share(b), low, high): Newcombe's hybrid score interval (at ``level()``) of a difference of
    two independent shares (from each share's Wilson interval; within [-1, 1]); none below MIN_EPISODES each."""
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if not (a.size and b.size):
        return math.nan, math.nan, math.nan
    (p1, l1, u1), (p2, l2, u2) = wilson(int(a.sum()), a.size), wilson(int(b.sum()), b.size)
    gap = p1 - p2
    if min(a.size, b.size) < MIN_EPISODES:
        return gap, math.nan, math.nan
    low = gap - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    high = gap + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return gap, max(-1.0, low), min(1.0, high)


def share_difference_test(a, b, offset: float = 0.0) -> float:
    """Two-sided p of the z-test of share(a) - share(b) = ``offset`` (unpooled standard error)."""
    from scipy.special import ndtr

    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    p1, p2 = a.mean(), b.mean()
    se = math.sqrt(p1 * (1 - p1) / a.size + p2 * (1 - p2) / b.size)
    if se == 0:
        return math.nan
    return float(2 * ndtr(-abs((p1 - p2 - offset) / se)))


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
    lo, hi = np.percentile(_bootstrap_means(v), _percentiles())
    return mean, min(float(lo), mean), max(float(hi), mean)


def difference_interval(a, b) -> tuple[float, float, float]:
    """(mean(a) - mean(b), low, high) for two independent samples, bootstrap; none below MIN_EPISODES each."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    gap = float(a.mean() - b.mean()) if a.size and b.size else math.nan
    if min(a.size, b.size) < MIN_EPISODES:
        return gap, math.nan, math.nan
    diffs = _bootstrap_means(a, 1) - _bootstrap_means(b, 2)
    lo, hi = np.percentile(diffs, _percentiles())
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


# The report's tests. scipy.stats takes 0.8-1.4 s to import here, more than the claims it serves; these
# are its computations on scipy.special's distribution functions (0.3 s), held to scipy.stats' own
# p-values by tests/analysis/test_stats.py.


def _t_p(t: float, df: float) -> float:
    """Two-sided p of Student's t statistic ``t`` with ``df`` degrees of freedom."""
    from scipy.special import stdtr

    return float(2 * stdtr(df, -abs(t)))


def welch_t_test(a, b) -> float:
    """Two-sided p of Welch's t-test of mean(a) = mean(b) (scipy's ``ttest_ind(equal_var=False)``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    with np.errstate(divide="ignore", invalid="ignore"):
        df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
        t = (a.mean() - b.mean()) / np.sqrt(va + vb)
    return _t_p(t, 1.0 if math.isnan(df) else df)


def one_sample_t_test(values, mean: float) -> float:
    """Two-sided p of the one-sample t-test of mean(values) = ``mean`` (scipy's ``ttest_1samp``)."""
    v = np.asarray(values, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (v.mean() - mean) / np.sqrt(v.var(ddof=1) / v.size)
    return _t_p(t, v.size - 1)


def paired_t_test(a, b) -> float:
    """Two-sided p of the paired t-test of mean(a - b) = 0 (scipy's ``ttest_rel``)."""
    return one_sample_t_test(np.asarray(a, float) - np.asarray(b, float), 0.0)


def binomial_test(successes: int, n: int, share: float) -> float:
    """Two-sided p of the exact binomial test of ``successes`` in ``n`` at ``share`` (scipy's
    ``binomtest``): the probability of every outcome no more likely than the one seen."""
    from scipy.special import bdtr, bdtrc, gammaln, xlog1py, xlogy

    k, p = int(successes), float(share)

    def pmf(x: int) -> float:  # in logs: the binomial coefficient alone overflows beyond n ~ 1000
        return float(
            np.exp(gammaln(n + 1) - gammaln(x + 1) - gammaln(n - x + 1) + xlogy(x, p) + xlog1py(n - x, -p))
        )

    def cdf(x: int) -> float:
        return 0.0 if x < 0 else 1.0 if x >= n else float(bdtr(x, n, p))

    def sf(x: int) -> float:
        return 1.0 if x < 0 else 0.0 if x >= n else float(bdtrc(x, n, p))

    def last_at_most(f, d: float, lo: int, hi: int) -> int:
        """The i in [lo - 1, hi] with f(i) <= d < f(i + 1), f ascending on [lo, hi]."""
        while lo < hi:
            mid = lo + (hi - lo) // 2
            if f(mid) < d:
                lo = mid + 1
            elif f(mid) > d:
                hi = mid - 1
            else:
                return mid
        return lo if f(lo) <= d else lo - 1

    d, rerr = pmf(k), 1 + 1e-7  # outcomes within 1e-7 of as likely count as as likely
    if k == p * n:
        return 1.0
    if k < p * n:
        y = n - last_at_most(lambda x: -pmf(x), -d * rerr, math.ceil(p * n), n)
        return min(1.0, cdf(k) + sf(n - y))
    y = last_at_most(pmf, d * rerr, 0, math.floor(p * n)) + 1
    return min(1.0, cdf(y - 1) + sf(k - 1))
