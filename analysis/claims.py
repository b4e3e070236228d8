"""The paper's claims as data: each with its words, its number, the statistic we compute, its smallest
effect of interest and the decision that gives its verdict. The report, the powered protocol and the tests
use this list only; docs/spec.md's inventory maps every claim of the paper to one of them.

A verdict is a decision on a 95% interval (percentile bootstrap for means and differences, Wilson for
shares, Newcombe for a difference of shares; ``analysis.stats``) against the claim's smallest effect of
interest (``THRESHOLD_SOURCES`` says where each comes from):
- ``agrees``: the whole interval is on the paper's side of it;
- ``differs``: the whole interval is on the other side: the data exclude the paper's effect (for a claimed
  difference, they exclude every difference that counts; for a claimed equivalence, every one within it);
- ``undecided``: the interval straddles it, or there are too few episodes for one (``stats.MIN_EPISODES``).
  The detail then says what the data still allow, and the power analysis how many episodes would decide it.
Each detail also names the test and its p-value (Welch's t-test, a z-test or a binomial test against the
threshold). A claim about every arm or team size differs when one part differs; a claim that holds
'sometimes' agrees when one part agrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
import pandas as pd

from museum.analysis.arms import arm_mode
from museum.analysis.stats import (
    MIN_EPISODES,
    binomial_test,
    confidence,
    difference_interval,
    has_interval,
    mean_interval,
    one_sample_t_test,
    share_difference_interval,
    share_difference_test,
    share_interval,
    welch_t_test,
    z_two_sided,
)
from museum.config import HEURISTIC_MODES, OUTSIDE_MODES

AGREES, DIFFERS, UNDECIDED = "agrees", "differs", "undecided"

PAPER_TRIALS = 30
"""trials per arm behind the paper's Fig. 2 and its tracker shares ("30 trials" in Sec. IV)"""

# The smallest effects of interest. Each is the paper's number, the paper's words, or -- where the paper
# gives neither -- a stated convention; ``THRESHOLD_SOURCES`` says which, and tests/analysis/test_claim_verdicts.py
# pins every value to it.
TRACK_ALL = 96.0
"""'the track target duration is around 98%': each arm's mean track % at least 98 - 2"""
TRACK_EFFECT = 1.0
"""'with coordination performs better' (tracking): coordination tracks at least this many points more"""
APF_WASTE_FACTOR = 2.0
"""'pure APF is unacceptable; the heuristics greatly shorten the waste': APF wastes at least this times the
worst heuristic"""
RATIO_SPREAD = 5.0
"""'if the parameter is appropriate, satisfactory; otherwise unacceptable': the heuristic arms' waste
spans at least this many points"""
WASTE_EFFECT = 2.0
"""the smallest waste difference (points) that counts as better or worse: 'as good as' is within it,
'better' and 'worse' are at least it"""
SLIGHTLY_BETTER = 1.0
"""'even slightly better in the heterogeneous robot group': learning at least this many points below the
heuristics' mean waste"""
NONE_SHARE = 1 - 0.05 ** (1 / PAPER_TRIALS)
"""'none of the robot pair results in the same weights' (0 of 30): shares above 9.5% show 0 of 30 less
than 5% of the time"""
SOME_SHARE = 1 - 0.5 ** (1 / PAPER_TRIALS)
"""'without coordination, the robots sometimes learn the same weights': a share at which 30 trials show an
equal pair more often than not (2.3%)"""
EQUAL_CONTRAST = 0.10
"""'sometimes' vs 'none' in Fig. 2: coordination lowers the share of equal pairs by at least 3 of the
paper's 30 trials"""
FIXED_LEVEL = 0.90
"""'various levels of weight difference, not a fixed one': the commonest level holds at most this share
(at least 3 of 30 trials at another level)"""
GAP_EFFECT = 0.29
"""'homogeneous ... a large weight difference is required; heterogeneous: not as large': homogeneous teams'
mean weight difference at least this above heterogeneous teams' (a tenth of the widest, 3.0 - 0.1)"""
EVEN_MARGIN = 18 / PAPER_TRIALS - 0.5
"""'almost the same chance (46.7%)', where 60% is 'more likely': robot 0's share within 50% +- the 10 points
the paper calls a lead"""
FASTER_TRACKER = 0.5 + (0.5 - 14 / PAPER_TRIALS)
"""'the faster robot is more likely to become the tracker (60% chance)': its share at least 50% plus the
3.3 points the paper calls 'almost the same' (53.3%)"""
TRACKED_ALL = 2.7
"""'almost all the targets are being tracked' (3 targets): each arm's mean at least 90% of them"""
TRACKED_SIMILAR = 0.15
"""'the average number of tracked target is quite similar in the four control modes': the arms' means within
this (5% of 3 targets) at every team size"""
BUSY_EFFECT = 0.5
"""the smallest difference in busy robots that counts ('requires more robots', 'as good as', 'worse'):
half a robot"""

PAPERS_NUMBER, PAPERS_WORDS, CONVENTION = "the paper's number", "the paper's words", "a convention"
THRESHOLD_SOURCES: dict[str, tuple[str, str]] = {
    "TRACK_ALL": (PAPERS_NUMBER, "Sec. IV-C1: 'around 98%', read as within 2 points"),
    "TRACK_EFFECT": (CONVENTION, "half the 2-point band of 'around 98%'"),
    "APF_WASTE_FACTOR": (
        PAPERS_WORDS,
        "Sec. IV-C1: 'greatly shorten the waste time', read as at least halve",
    ),
    "RATIO_SPREAD": (CONVENTION, "two and a half times WASTE_EFFECT: 'unacceptable' vs 'satisfactory'"),
    "WASTE_EFFECT": (CONVENTION, "2 points of waste, a tenth of the heuristics' 10-40% range in Fig. 3"),
    "SLIGHTLY_BETTER": (CONVENTION, "half of WASTE_EFFECT: 'slightly'"),
    "NONE_SHARE": (PAPERS_NUMBER, "Sec. IV-C1: none of 30 trials, 1 - 0.05^(1/30)"),
    "SOME_SHARE": (PAPERS_NUMBER, "Sec. IV-C1: some of 30 trials ('sometimes'), 1 - 0.5^(1/30)"),
    "EQUAL_CONTRAST": (PAPERS_NUMBER, "Fig. 2: 3 of the paper's 30 trials, 'sometimes' against 'none'"),
    "FIXED_LEVEL": (PAPERS_NUMBER, "Fig. 2: 'not a fixed one', 3 of the paper's 30 trials at another level"),
    "GAP_EFFECT": (CONVENTION, "a tenth of the widest weight difference, 3.0 - 0.1"),
    "EVEN_MARGIN": (PAPERS_NUMBER, "Sec. IV-C1: 60% (18 of 30) is 'more likely', 10 points from 50%"),
    "FASTER_TRACKER": (
        PAPERS_NUMBER,
        "Sec. IV-C1: 46.7% (14 of 30) is 'almost the same chance', 3.3 points from 50%",
    ),
    "TRACKED_ALL": (PAPERS_WORDS, "Sec. IV-C2: 'almost all the targets', read as 90% of 3"),
    "TRACKED_SIMILAR": (CONVENTION, "5% of the 3 targets: 'quite similar'"),
    "BUSY_EFFECT": (CONVENTION, "half a robot"),
}
"""each threshold's source: the paper's number (quoted, with how it becomes the threshold), the paper's
words (and how we read them), or a convention where the paper gives neither"""


@dataclass(frozen=True)
class Result:
    """What a claim's evaluation found."""

    ours: str  # our numbers
    verdict: str  # AGREES, DIFFERS or UNDECIDED
    detail: str  # the test, its interval and p-value, and what the data still allow
    n: int = 0  # episodes in the smallest cell the claim uses
    n_needed: float = math.nan  # episodes per cell to decide it at 95% confidence and 80% power (inf: never)
    open_cells: tuple[tuple[str | None, int | None], ...] | None = None
    """(arm, team size) of the parts still undecided, None for any; None: every cell the claim uses"""
    decisive: str = ""
    """for a claim of several parts: the first part whose verdict is the claim's, its numbers and test"""

    def headline(self) -> str:
        """Our numbers and the test, without what the data still allow (the deciding part's, for a claim
        of several parts)."""
        return self.decisive or f"{self.ours}; {test_part(self.detail)}"


def test_part(detail: str) -> str:
    """A detail without what the data still allow (``_allows``' words)."""
    return detail.split(ALLOWS)[0]


ALLOWS = "; the data allow"
"""how every detail's 'what the data still allow' begins (``_allows``)"""


Z_POWER80 = 0.8416212335729143
"""z of 80% power"""


def z_power() -> float:
    """z of a two-sided test at the intervals' level (``stats.level``) plus z of 80% power: the effect must
    be this many standard errors away (2.80 at 95%)."""
    return z_two_sided() + Z_POWER80


def _at_least_min(n: float) -> float:
    """n rounded up, and never below MIN_EPISODES (fewer give no interval at all)."""
    return float(max(MIN_EPISODES, math.ceil(n))) if not math.isnan(n) else math.nan


def n_for_difference(a, b, effect: float) -> float:
    """Episodes per arm for a difference of means ``effect`` away from its threshold (observed variances)."""
    if not effect > 0:
        return math.inf
    var = np.var(a, ddof=1) + np.var(b, ddof=1) if min(len(a), len(b)) > 1 else math.nan
    return _at_least_min(z_power() ** 2 * var / effect**2 if var > 0 else 0.0)


def n_for_mean(values, effect: float) -> float:
    """Episodes for one mean ``effect`` away from its threshold."""
    if not effect > 0:
        return math.inf
    var = np.var(values, ddof=1) if len(values) > 1 else math.nan
    return _at_least_min(z_power() ** 2 * var / effect**2 if var > 0 else 0.0)


def n_for_share(share: float, bound: float) -> float:
    """Episodes for a share to be told from ``bound`` (the normal approximation of the binomial test)."""
    if share == bound:
        return math.inf
    z_a, z_b = z_two_sided(), Z_POWER80
    root = z_a * math.sqrt(bound * (1 - bound)) + z_b * math.sqrt(share * (1 - share))
    return _at_least_min((root / (share - bound)) ** 2)


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how it is decided."""

    id: str
    paper: str  # the paper's words
    paper_value: str  # the paper's number
    statistic: str  # what we compute
    threshold: str  # the named threshold
    test: str  # the decision
    needs: str  # what data it needs (the report's 'Missing' line)
    evaluate: Callable[[pd.DataFrame], Result | None]  # None: the data it needs are absent
    uses: Callable[[str, str, str], bool]  # (scenario, team, arm) -> whether it reads that cell's episodes


def cells(scenario: str, team: str | None = None, arms: tuple[str, ...] = ("any",)):
    """The ``uses`` predicate of a claim on ``scenario`` (and ``team``), for arms among: any, apf,
    heuristic, learn, learn (no coord)."""

    def uses(cell_scenario: str, cell_team: str, arm: str) -> bool:
        kind = "heuristic" if arm_mode(arm) in HEURISTIC_MODES else arm
        return (cell_scenario == scenario and (team is None or cell_team == team)
                and ("any" in arms or kind in arms))  # fmt: skip

    return uses


# --- decisions ---------------------------------------------------------------------------------------------
# Every claim is decided on a 95% interval against its smallest effect of interest: wholly on the paper's
# side of it, the claim agrees; wholly on the other side -- the interval excludes the paper's effect -- it
# differs; across it, undecided. For a claimed difference the threshold is the smallest difference that
# counts, never 0, so an interval around no difference differs, and every claim is decided at a finite n.


def decide_at_least(low: float, high: float, bound: float) -> str:
    """The claim: the quantity is at least ``bound``."""
    if not has_interval(low):
        return UNDECIDED
    return AGREES if low >= bound else DIFFERS if high < bound else UNDECIDED


def decide_at_most(low: float, high: float, bound: float) -> str:
    """The claim: the quantity is at most ``bound``."""
    if not has_interval(low):
        return UNDECIDED
    return AGREES if high <= bound else DIFFERS if low > bound else UNDECIDED


def decide_within(low: float, high: float, lo_bound: float, hi_bound: float) -> str:
    """The claim: the quantity lies within [lo_bound, hi_bound] (an equivalence test)."""
    if not has_interval(low):
        return UNDECIDED
    if lo_bound <= low and high <= hi_bound:
        return AGREES
    return DIFFERS if high < lo_bound or low > hi_bound else UNDECIDED


def every(verdicts: list[str]) -> str:
    """A claim about every part (each arm, each team size): one part that differs makes it differ."""
    return DIFFERS if DIFFERS in verdicts else UNDECIDED if UNDECIDED in verdicts else AGREES


def some(verdicts: list[str]) -> str:
    """A claim that holds 'sometimes' (in some team or team size): one part that agrees makes it agree."""
    return AGREES if AGREES in verdicts else UNDECIDED if UNDECIDED in verdicts else DIFFERS


def _p(p: float) -> str:
    return "p n/a" if p is None or math.isnan(p) else f"p = {p:.2g}"


def welch_p(a, b, offset: float = 0.0) -> float:
    """Two-sided p of Welch's t-test of mean(a) - mean(b) = offset."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if min(a.size, b.size) < 2 or (np.ptp(a) == 0 and np.ptp(b) == 0):
        return math.nan
    return welch_t_test(a, b + offset)  # one constant sample (every episode tracked 100%) is still a test


def one_sample_p(values, bound: float) -> float:
    """Two-sided p of the one-sample t-test of mean = bound."""
    v = np.asarray(values, float)
    if v.size < 2 or np.ptp(v) == 0:
        return math.nan
    return one_sample_t_test(v, bound)


def binomial_p(successes: int, n: int, share: float) -> float:
    """Two-sided p of the exact binomial test of the share = ``share``."""
    return binomial_test(successes, n, share) if n else math.nan


def _interval(mean: float, low: float, high: float, digits: int = 1, scale: float = 1.0) -> str:
    if not has_interval(low):
        return f"{scale * mean:.{digits}f} (too few episodes for an interval)"
    return f"{scale * mean:.{digits}f} [{scale * low:.{digits}f}, {scale * high:.{digits}f}]"


def _allows(verdict: str, low: float, text: str) -> str:
    """What the data still allow, after a verdict other than 'agrees' ('no interval' without one)."""
    if verdict == AGREES:
        return ""
    return f"; {text}" if has_interval(low) else "; the data allow anything (no interval)"


class Decision(NamedTuple):
    gap: float
    verdict: str
    detail: str
    n: int
    n_needed: float


def difference_decision(
    a, b, label: str, unit: str, decide, bound: float, allows, digits: int = 1, equivalence: bool = False,
) -> Decision:  # fmt: skip
    """The claim that mean(a) - mean(b) compares to ``bound`` as ``decide`` says (``equivalence``: lies
    within +-bound); ``allows(low, high)`` words what the interval still allows; Welch's test is of the
    gap = ``bound`` (of no gap for an equivalence)."""
    gap, lo, hi = difference_interval(a, b)
    verdict = decide(lo, hi, bound)
    unit = f" {unit}" if unit else ""
    detail = (f"{label}: {_interval(gap, lo, hi, digits)}{unit}, Welch "
              f"{_p(welch_p(a, b, 0.0 if equivalence else bound))}"
              + _allows(verdict, lo, allows(lo, hi)))  # fmt: skip
    effect = bound - abs(gap) if equivalence else abs(gap - bound)
    return Decision(gap, verdict, detail, min(len(a), len(b)), n_for_difference(a, b, effect))


def combined(parts: dict[str, Result], rule, sizes: dict[str, int] | None = None) -> Result:
    """One result of the parts of a claim (each team or team size), joined by ``rule`` (``every`` or
    ``some``): our numbers and details part by part, the smallest part's n, the most episodes an undecided
    part still needs, and (``sizes``: each part's team size) the team sizes still undecided."""
    verdict = rule([r.verdict for r in parts.values()])
    ours = "; ".join(f"{k}: {r.ours}" for k, r in parts.items())
    detail = "; ".join(f"{k}: {r.detail}" for k, r in parts.items())
    undecided = [k for k, r in parts.items() if r.verdict == UNDECIDED]
    needed = max(parts[k].n_needed for k in undecided) if verdict == UNDECIDED and undecided else math.nan
    open_cells = tuple((None, sizes[k]) for k in undecided) if sizes is not None else None
    first = next(k for k, r in parts.items() if r.verdict == verdict)
    decisive = f"{first}: {parts[first].ours}; {test_part(parts[first].detail)}"
    return Result(ours, verdict, detail, min(r.n for r in parts.values()), needed, open_cells, decisive)


# --- selections ----------------------------------------------------------------------------------------


def _scenario(df: pd.DataFrame, name: str) -> pd.DataFrame:
    return df[df["scenario"] == name] if "scenario" in df else df[:0]


def _team(df: pd.DataFrame, team: str) -> pd.DataFrame:
    return df[df["team"] == team]


def heuristic_arms(df: pd.DataFrame) -> list[str]:
    return sorted(a for a in df["arm"].unique() if arm_mode(a) in HEURISTIC_MODES)


def _values(df: pd.DataFrame, arm: str, column: str) -> np.ndarray:
    return df.loc[df["arm"] == arm, column].to_numpy(float)


def _pooled(df: pd.DataFrame, arms: list[str], column: str) -> np.ndarray:
    return np.concatenate([_values(df, a, column) for a in arms])


def _learners(df: pd.DataFrame, coordination: bool) -> pd.DataFrame:
    """Learning trials with a learning outcome (two or more robots), with or without coordination."""
    learn = df[(df["mode"] == "learn") & df["weight_diff_level"].notna()]
    return learn[learn["coordination"].astype(bool) == coordination]


def _team_sizes(e: pd.DataFrame) -> list[int]:
    return sorted(int(n) for n in e["n_robots"].unique())


def _size(e: pd.DataFrame, n: int) -> pd.DataFrame:
    return e[e["n_robots"].astype(int) == n]


# --- the claims ----------------------------------------------------------------------------------------


def every_arm_at_least(column: str, bound: float, digits: int, scenario: str):
    """Each arm's mean ``column`` (at each team size) is at least ``bound`` (the worst decides)."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        s = _scenario(df, scenario)
        if s.empty:
            return None
        sized = s["n_robots"].nunique() > 1
        if sized:
            groups = {(a, int(n)): g[column].to_numpy(float) for (a, n), g in s.groupby(["arm", "n_robots"])}
        else:  # one team size: an arm's teams together
            groups = {(a, None): g[column].to_numpy(float) for a, g in s.groupby("arm")}
        stats = {a: mean_interval(v) for a, v in groups.items()}
        verdicts = {a: decide_at_least(lo, hi, bound) for a, (_, lo, hi) in stats.items()}
        verdict = every(list(verdicts.values()))
        worst = min(stats, key=lambda a: stats[a][0])
        lowest = min((lo for _, lo, _ in stats.values() if has_interval(lo)), default=math.nan)
        name = f"{worst[0]}" + (f" at {worst[1]} robots" if sized else "")
        detail = (f"worst arm {name}: {_interval(*stats[worst], digits)}, one-sample t vs {bound:g}: "
                  f"{_p(one_sample_p(groups[worst], bound))}"
                  + _allows(verdict, lowest, f"the data allow a mean as low as {lowest:.{digits}f}"))  # fmt: skip
        open_cells = tuple(a for a, v in verdicts.items() if v == UNDECIDED)
        needed = max(
            (n_for_mean(groups[a], abs(groups[a].mean() - bound)) for a in open_cells), default=math.nan
        )
        means = [m for m, _, _ in stats.values()]
        ours = f"{min(means):.{digits}f}-{max(means):.{digits}f} over {len(stats)} arms" + (
            " and team sizes" if sized else ""
        )
        return Result(ours, verdict, detail, min(len(v) for v in groups.values()), needed, open_cells)

    return evaluate


def against_worst_heuristic(df: pd.DataFrame, team: str, arm: str):
    """(the team's simplest rows, its heuristic arms, the one that wastes most, the waste of ``arm``, that
    of the worst heuristic), or None when either is absent."""
    t = _team(_scenario(df, "simplest"), team)
    heur = heuristic_arms(t)
    if arm not in set(t["arm"]) or not heur:
        return None
    worst = max(heur, key=lambda a: _values(t, a, "waste_pct").mean())
    return t, heur, worst, _values(t, arm, "waste_pct"), _values(t, worst, "waste_pct")


def versus_heuristics(team: str, arm: str, judge):
    """A claim on ``arm``'s waste against the heuristics': ``judge(*against_worst_heuristic(...))``."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        found = against_worst_heuristic(df, team, arm)
        return None if found is None else judge(*found)

    return evaluate


def apf_far_above(t, heur, worst, apf, worst_v) -> Result:
    """APF's waste at least APF_WASTE_FACTOR times the worst heuristic's."""
    d = difference_decision(
        apf, APF_WASTE_FACTOR * worst_v, f"APF - {APF_WASTE_FACTOR:g} x {worst}", "points", decide_at_least,
        0.0, lambda lo, hi: f"the data allow APF as low as {lo:+.1f} points from {APF_WASTE_FACTOR:g}x",
    )  # fmt: skip
    best = min(_values(t, a, "waste_pct").mean() for a in heur)
    return Result(f"APF {apf.mean():.1f}% vs heuristics {best:.1f}-{worst_v.mean():.1f}%", d.verdict, d.detail,
                  d.n, d.n_needed)  # fmt: skip


def ratio_sensitivity(team: str):
    def evaluate(df: pd.DataFrame) -> Result | None:
        t = _team(_scenario(df, "simplest"), team)
        heur = heuristic_arms(t)
        if len(heur) < 2:
            return None
        means = {a: _values(t, a, "waste_pct").mean() for a in heur}
        hi_arm, lo_arm = max(means, key=means.get), min(means, key=means.get)
        d = difference_decision(
            _values(t, hi_arm, "waste_pct"), _values(t, lo_arm, "waste_pct"), f"{hi_arm} - {lo_arm}",
            f"points vs {RATIO_SPREAD:g}", decide_at_least, RATIO_SPREAD,
            lambda lo, hi: f"the data allow a spread up to {hi:.1f} points",
        )  # fmt: skip
        return Result(f"range across ratios {d.gap:.1f} points", d.verdict, d.detail, d.n, d.n_needed)

    return evaluate


def learning_versus_heuristics(bound: float, words: str):
    """Learning's waste minus the heuristics' mean (their arms pooled) at most ``bound`` points."""

    def judge(t, heur, worst, learn, worst_v) -> Result:
        pooled = _pooled(t, heur, "waste_pct")
        d = difference_decision(
            learn, pooled, "learn - heuristics' mean", f"points vs {bound:+g}", decide_at_most, bound,
            lambda lo, hi: f"the data allow learning {words} from {lo:+.1f} to {hi:+.1f} points",
        )  # fmt: skip
        ours = (
            f"learn {learn.mean():.1f}% vs heuristics {pooled.mean():.1f}% (arms up to {worst_v.mean():.1f}%)"
        )
        return Result(ours, d.verdict, d.detail, d.n, d.n_needed)

    return judge


def learning_worse_than_selective(scenario: str):
    """'the learning control mode is sometimes worse than the selective-adjust weight heuristic ... in
    both the simplest scenario and the extend scenario': in some team (simplest, waste) or team size
    (extended, busy robots), learning at least the smallest effect worse than the better selective arm."""
    column, bound, unit, digits = (
        ("waste_pct", WASTE_EFFECT, "points", 1) if scenario == "simplest" else ("busy_robots", BUSY_EFFECT, "robots", 2)
    )  # fmt: skip

    def evaluate(df: pd.DataFrame) -> Result | None:
        s = _scenario(df, scenario)
        if s.empty:
            return None
        groups = ([(t, _team(s, t)) for t in sorted(s["team"].unique())] if scenario == "simplest"
                  else [(f"{n} robots", _size(s, n)) for n in _team_sizes(s)])  # fmt: skip
        parts = {}
        for name, g in groups:
            selective = [a for a in g["arm"].unique() if arm_mode(a) == "selective"]
            if "learn" not in set(g["arm"]) or not selective:
                continue
            best = min(selective, key=lambda a: _values(g, a, column).mean())
            learn = _values(g, "learn", column)
            d = difference_decision(
                learn, _values(g, best, column), f"learn - {best}", f"{unit} vs +{bound:g}", decide_at_least,
                bound, lambda lo, hi: f"the data allow learning worse by up to {hi:+.{digits}f}", digits=digits,
            )  # fmt: skip
            parts[name] = Result(f"{d.gap:+.{digits}f}", d.verdict, d.detail, d.n, d.n_needed)
        return combined(parts, some) if parts else None

    return evaluate


def coordination_better(team: str, column: str):
    """'the learning with coordination performs better than the learning without coordination': less
    waste (by WASTE_EFFECT) or more tracking (by TRACK_EFFECT), learn against learn_nc."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        t = _team(_scenario(df, "simplest"), team)
        arms_here = set(t["arm"])
        if not {"learn", "learn (no coord)"} <= arms_here:
            return None
        coord, free = _values(t, "learn", column), _values(t, "learn (no coord)", column)
        if column == "waste_pct":
            a, b, label, bound = free, coord, "no coord - coord", WASTE_EFFECT
        else:
            a, b, label, bound = coord, free, "coord - no coord", TRACK_EFFECT
        d = difference_decision(
            a, b, label, f"points vs +{bound:g}", decide_at_least, bound,
            lambda lo, hi: f"the data allow coordination better by up to {hi:+.1f} points",
        )  # fmt: skip
        return Result(f"coord {coord.mean():.1f}% vs no coord {free.mean():.1f}%", d.verdict, d.detail, d.n,
                      d.n_needed)  # fmt: skip

    return evaluate


def equal_weight_flags(df: pd.DataFrame, coordination: bool) -> np.ndarray:
    """One flag per learning trial of the simplest scenario (both teams), with or without coordination: it
    ended with equal weights in (1,1)."""
    part = _learners(_scenario(df, "simplest"), coordination)
    return (part["weight_diff_level"] == 0).to_numpy()


def per_cell(needed: float, df: pd.DataFrame) -> float:
    """Trials per cell for a claim that pools the learning trials of both teams of the simplest scenario."""
    teams = max(1, _scenario(df, "simplest")["team"].nunique())
    return needed if math.isinf(needed) or math.isnan(needed) else _at_least_min(needed / teams)


def n_for_share_difference(p1: float, p2: float, effect: float) -> float:
    """Trials per arm for a difference of shares ``effect`` away from its threshold."""
    if not effect > 0:
        return math.inf
    return _at_least_min(z_power() ** 2 * (p1 * (1 - p1) + p2 * (1 - p2)) / effect**2)


def coordination_contrast(df: pd.DataFrame) -> Result | None:
    """Fig. 2 as one contrast: the share of equal-weight pairs without coordination minus with it, at least
    EQUAL_CONTRAST."""
    free, coord = equal_weight_flags(df, False), equal_weight_flags(df, True)
    if free.size == 0 or coord.size == 0:
        return None
    gap, lo, hi = share_difference_interval(free, coord)
    verdict = decide_at_least(lo, hi, EQUAL_CONTRAST)
    detail = (f"no coord - coord: {_interval(gap, lo, hi, 1, 100)} points (Newcombe) vs "
              f"+{100 * EQUAL_CONTRAST:g}, z-test {_p(share_difference_test(free, coord, EQUAL_CONTRAST))}"
              + _allows(verdict, lo, f"the data allow a contrast up to {100 * hi:+.1f} points"))  # fmt: skip
    needed = per_cell(n_for_share_difference(free.mean(), coord.mean(), abs(gap - EQUAL_CONTRAST)), df)
    ours = (
        f"equal weights {100 * free.mean():.1f}% without ({int(free.sum())} of {free.size}) vs "
        f"{100 * coord.mean():.1f}% with coordination ({int(coord.sum())} of {coord.size})"
    )
    return Result(ours, verdict, detail, min(free.size, coord.size), needed)


def equal_weights(coordination: bool):
    def evaluate(df: pd.DataFrame) -> Result | None:
        flags = equal_weight_flags(df, coordination)
        if flags.size == 0:
            return None
        share, lo, hi = share_interval(flags)
        k, n = int(flags.sum()), flags.size
        bound = NONE_SHARE if coordination else SOME_SHARE
        if coordination:
            verdict = decide_at_most(lo, hi, bound)
            allows = f"the data allow up to {100 * hi:.1f}% equal"
        else:
            verdict = decide_at_least(lo, hi, bound)
            allows = f"the data allow as few as {100 * lo:.1f}% equal"
        side = "at most" if coordination else "at least"
        detail = (f"{k} of {n}, Wilson {_interval(share, lo, hi, 1, 100)} % vs {side} {100 * bound:.1f}%, "
                  f"binomial {_p(binomial_p(k, n, bound))}" + _allows(verdict, lo, allows))  # fmt: skip
        return Result(f"{100 * share:.1f}% of trials equal ({k} of {n})", verdict, detail, n,
                      per_cell(n_for_share(share, bound), df))  # fmt: skip

    return evaluate


def various_levels(team: str):
    """'the learning results in various levels of weight difference; but not a fixed one': the commonest
    level of a team's coordinated learners holds at most FIXED_LEVEL of its trials."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        t = _team(_learners(_scenario(df, "simplest"), True), team)
        if t.empty:
            return None
        levels = t["weight_diff_level"].astype(int)
        common = int(levels.value_counts().idxmax())
        flags = (levels == common).to_numpy()
        share, lo, hi = share_interval(flags)
        verdict = decide_at_most(lo, hi, FIXED_LEVEL)
        counts = ", ".join(f"level {lv}: {c}" for lv, c in sorted(levels.value_counts().items()))
        detail = (f"level {common}: Wilson {_interval(share, lo, hi, 0, 100)} % vs at most {100 * FIXED_LEVEL:g}%, "
                  f"binomial {_p(binomial_p(int(flags.sum()), flags.size, FIXED_LEVEL))}"
                  + _allows(verdict, lo, f"the data allow {100 * hi:.0f}% at one level"))  # fmt: skip
        return Result(counts, verdict, detail, flags.size, n_for_share(share, FIXED_LEVEL))

    return evaluate


def weight_gap(df: pd.DataFrame) -> Result | None:
    lc = _learners(_scenario(df, "simplest"), True)
    by_team = (
        {t: g["weight_diff"].to_numpy(float) for t, g in lc.groupby("team")} if "weight_diff" in lc else {}
    )
    if not {"homogeneous", "heterogeneous"} <= set(by_team):
        return None
    hom, het = by_team["homogeneous"], by_team["heterogeneous"]
    d = difference_decision(
        hom, het, "homogeneous - heterogeneous", f"vs +{GAP_EFFECT:g}", decide_at_least, GAP_EFFECT,
        lambda lo, hi: f"the data allow a gap from {lo:+.2f} to {hi:+.2f}", digits=2,
    )  # fmt: skip
    return Result(
        f"mean difference {hom.mean():.2f} vs {het.mean():.2f}", d.verdict, d.detail, d.n, d.n_needed
    )


def tracker_share(team: str):
    def evaluate(df: pd.DataFrame) -> Result | None:
        t = _team(_learners(_scenario(df, "simplest"), True), team)
        if t.empty:
            return None
        flags = (t["tracker"] == 0).to_numpy()
        share, lo, hi = share_interval(flags)
        k, n = int(flags.sum()), flags.size
        if team == "heterogeneous":
            verdict = decide_at_least(lo, hi, FASTER_TRACKER)
            test = f"vs at least {100 * FASTER_TRACKER:.1f}%, binomial {_p(binomial_p(k, n, FASTER_TRACKER))}"
            allows = f"the data allow a share up to {100 * hi:.0f}%"
            needed = n_for_share(share, FASTER_TRACKER)
        else:
            verdict = decide_within(lo, hi, 0.5 - EVEN_MARGIN, 0.5 + EVEN_MARGIN)
            test = (
                f"equivalence to 50% +- {100 * EVEN_MARGIN:.0f}; binomial vs 50%: {_p(binomial_p(k, n, 0.5))}"
            )
            allows = f"the data allow {100 * lo:.0f}-{100 * hi:.0f}%"
            effect = EVEN_MARGIN - abs(share - 0.5)  # from the nearer bound
            needed = (_at_least_min((z_power() * math.sqrt(share * (1 - share)) / effect) ** 2)
                      if effect > 0 else n_for_share(share, 0.5 + math.copysign(EVEN_MARGIN, share - 0.5)))  # fmt: skip
        detail = (f"Wilson {_interval(share, lo, hi, 0, 100)} %, n = {n}, {test}"
                  + _allows(verdict, lo, allows))  # fmt: skip
        return Result(f"{100 * share:.0f}% ({k} of {n})", verdict, detail, n, needed)

    return evaluate


def per_team_size(judge, rule=every):
    """A claim of Fig. 4 or 5, 'across 3-12 robots': ``judge(rows of one team size)`` at every size,
    joined by ``rule``."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        e = _scenario(df, "extended")
        if e.empty:
            return None
        parts = {f"{n} robots": r for n in _team_sizes(e) if (r := judge(_size(e, n))) is not None}
        return combined(parts, rule, {f"{n} robots": n for n in _team_sizes(e)}) if parts else None

    return evaluate


def tracked_similar(e: pd.DataFrame) -> Result | None:
    """The most and the least tracking arms of a team size within TRACKED_SIMILAR."""
    if e["arm"].nunique() < 2:
        return None
    means = e.groupby("arm")["tracked_targets"].mean()
    top, bottom = means.idxmax(), means.idxmin()
    d = difference_decision(
        _values(e, top, "tracked_targets"), _values(e, bottom, "tracked_targets"), f"{top} - {bottom}",
        f"targets vs at most {TRACKED_SIMILAR:g}", decide_at_most, TRACKED_SIMILAR,
        lambda lo, hi: f"the data allow the arms {hi:.2f} apart", digits=2,
    )  # fmt: skip
    return Result(f"{means.min():.2f}-{means.max():.2f}", d.verdict, d.detail, d.n, d.n_needed)


def apf_busiest(e: pd.DataFrame) -> Result | None:
    """APF's busy robots at least BUSY_EFFECT above the busiest other arm's."""
    others = [a for a in e["arm"].unique() if a != "apf"]
    if "apf" not in set(e["arm"]) or not heuristic_arms(e):
        return None
    busiest = max(others, key=lambda a: _values(e, a, "busy_robots").mean())
    apf = _values(e, "apf", "busy_robots")
    d = difference_decision(
        apf, _values(e, busiest, "busy_robots"), f"APF - {busiest}", f"robots vs +{BUSY_EFFECT:g}",
        decide_at_least, BUSY_EFFECT, lambda lo, hi: f"the data allow APF up to {hi:+.2f} robots above",
        digits=2,
    )  # fmt: skip
    return Result(f"APF {apf.mean():.2f}, others up to {_values(e, busiest, 'busy_robots').mean():.2f}",
                  d.verdict, d.detail, d.n, d.n_needed)  # fmt: skip


def learning_busy(e: pd.DataFrame) -> Result | None:
    """Learning's busy robots within +-BUSY_EFFECT of the heuristics' (pooled)."""
    heur = heuristic_arms(e)
    if "learn" not in set(e["arm"]) or not heur:
        return None
    learn, pooled = _values(e, "learn", "busy_robots"), _pooled(e, heur, "busy_robots")
    d = difference_decision(
        learn, pooled, "learn - heuristics", f"robots, equivalence to +-{BUSY_EFFECT:g}",
        lambda lo, hi, bound: decide_within(lo, hi, -bound, bound), BUSY_EFFECT,
        lambda lo, hi: f"the data allow {lo:+.2f} to {hi:+.2f}", digits=2, equivalence=True,
    )  # fmt: skip
    return Result(f"learn {learn.mean():.2f} vs {pooled.mean():.2f}", d.verdict, d.detail, d.n, d.n_needed)


TEAMS = ("homogeneous", "heterogeneous")

CLAIMS: tuple[Claim, ...] = (
    Claim("simplest_tracking", "Simplest: whatever the control mode, tracking is around 98% of the time",
          "~98%", "mean track % per arm", f"TRACK_ALL = {TRACK_ALL:g}", "each arm's bootstrap interval vs the threshold",
          "scenario=simplest runs", every_arm_at_least("track_pct", TRACK_ALL, 1, "simplest"), cells("simplest")),
    *(c for team in TEAMS for c in (
        Claim(f"coordination_waste_{team}", f"Sec. IV-C1 ({team}): learning with coordination performs better than "
              "without (waste)", "better", "waste % without minus with coordination", f"WASTE_EFFECT = {WASTE_EFFECT:g}",
              "bootstrap interval of the difference vs the smallest effect", f"mode=learn and learn_nc runs, team={team}",
              coordination_better(team, "waste_pct"), cells("simplest", team, ("learn", "learn (no coord)"))),
        Claim(f"coordination_tracking_{team}", f"Sec. IV-C1 ({team}): learning with coordination performs better "
              "than without (tracking)", "better", "track % with minus without coordination",
              f"TRACK_EFFECT = {TRACK_EFFECT:g}", "bootstrap interval of the difference vs the smallest effect",
              f"mode=learn and learn_nc runs, team={team}", coordination_better(team, "track_pct"),
              cells("simplest", team, ("learn", "learn (no coord)"))),
    )),
    Claim("fig2_coordination_contrast", "Fig. 2: coordination removes the equal-weight pairs that learning without "
          "it sometimes ends with", "some of 30 vs none of 30", "share of equal weights in (1,1) without minus with "
          "coordination (both teams)", f"EQUAL_CONTRAST = {EQUAL_CONTRAST:g}", "Newcombe interval of the difference "
          "vs the smallest effect", "mode=learn and learn_nc runs (2 robots)", coordination_contrast,
          cells("simplest", arms=("learn", "learn (no coord)"))),
    Claim("fig2_coordination_none_equal", "Fig. 2: with coordination, none of the pairs ends with equal weights in "
          "(1,1)", "0 of 30", "share of coordinated learning trials ending with equal weights in (1,1)",
          f"NONE_SHARE = {NONE_SHARE:.4f}", "Wilson interval vs the threshold", "mode=learn runs (2 robots)",
          equal_weights(True), cells("simplest", arms=("learn",))),
    Claim("fig2_no_coordination_some_equal", "Fig. 2: without coordination, the robots sometimes learn the same "
          "weights", "some of 30", "share of uncoordinated trials ending with equal weights",
          f"SOME_SHARE = {SOME_SHARE:.4f}", "Wilson interval vs the threshold", "mode=learn_nc runs (2 robots)",
          equal_weights(False), cells("simplest", arms=("learn (no coord)",))),
    *(Claim(f"fig2_various_levels_{team}", f"Fig. 2 ({team}): learning results in various levels of weight "
            "difference, not a fixed one", "several levels", "share of coordinated trials at the commonest level",
            f"FIXED_LEVEL = {FIXED_LEVEL:g}", "Wilson interval vs the threshold", f"mode=learn runs, team={team}",
            various_levels(team), cells("simplest", team, ("learn",))) for team in TEAMS),
    Claim("fig2_weight_gap", "Fig. 2: homogeneous teams learn larger weight differences than heterogeneous ones",
          "larger", "mean weight difference in (1,1), homogeneous minus heterogeneous",
          f"GAP_EFFECT = {GAP_EFFECT:g}", "bootstrap interval of the difference vs the smallest effect",
          "mode=learn runs of both teams", weight_gap, cells("simplest", arms=("learn",))),
    Claim("tracker_heterogeneous", "heterogeneous: the faster robot is more likely to become the tracker (60% "
          "chance)", "60%", "share of trials in which robot 0 (30% faster) is the tracker",
          f"FASTER_TRACKER = {FASTER_TRACKER:.3f}", "Wilson interval vs the threshold",
          "mode=learn runs, team=heterogeneous", tracker_share("heterogeneous"),
          cells("simplest", "heterogeneous", ("learn",))),
    Claim("tracker_homogeneous", "homogeneous: the two robots have almost the same chance to become the tracker "
          "(46.7%)", "46.7%", "share of trials in which robot 0 is the tracker", f"EVEN_MARGIN = {EVEN_MARGIN:.2f}",
          "Wilson interval within 50% +- the margin (equivalence)", "mode=learn runs, team=homogeneous",
          tracker_share("homogeneous"), cells("simplest", "homogeneous", ("learn",))),
    *(c for team in TEAMS for c in (
        Claim(f"fig3_apf_{team}", f"Fig. 3 ({team}): pure APF is unacceptable; the heuristics greatly shorten the "
              "waste", "APF ~90%, heuristics 10-40%", "waste % of APF minus APF_WASTE_FACTOR x the worst heuristic's",
              f"APF_WASTE_FACTOR = {APF_WASTE_FACTOR:g}", "bootstrap interval of the difference vs 0",
              f"mode=apf and mode=all or selective runs, team={team}", versus_heuristics(team, "apf", apf_far_above),
              cells("simplest", team, ("apf", "heuristic"))),
        Claim(f"fig3_ratio_{team}", f"Fig. 3 ({team}): the heuristics depend on their ratio (satisfactory if it is "
              "appropriate, otherwise unacceptable)", "waste varies with the ratio",
              "waste % of the worst minus the best heuristic arm", f"RATIO_SPREAD = {RATIO_SPREAD:g}",
              "bootstrap interval of the difference vs the threshold", f"two or more heuristic arms, team={team}",
              ratio_sensitivity(team), cells("simplest", team, ("heuristic",))),
        Claim(f"fig3_learning_{team}", f"Fig. 3 ({team}): learning is as good as the two heuristics",
              "within the heuristics' range", "waste % of learning minus the heuristics' mean",
              f"WASTE_EFFECT = {WASTE_EFFECT:g}", "bootstrap interval of the difference vs +the smallest effect "
              "(non-inferiority)", f"mode=learn and heuristic runs, team={team}",
              versus_heuristics(team, "learn", learning_versus_heuristics(WASTE_EFFECT, "worse")),
              cells("simplest", team, ("learn", "heuristic"))),
    )),
    Claim("fig3_learning_better_heterogeneous", "Fig. 3 (heterogeneous): learning is even slightly better than "
          "the heuristics", "slightly better", "waste % of learning minus the heuristics' mean",
          f"SLIGHTLY_BETTER = {SLIGHTLY_BETTER:g}", "bootstrap interval of the difference vs -the smallest effect",
          "mode=learn and heuristic runs, team=heterogeneous",
          versus_heuristics("heterogeneous", "learn", learning_versus_heuristics(-SLIGHTLY_BETTER, "below them")),
          cells("simplest", "heterogeneous", ("learn", "heuristic"))),
    Claim("learning_worse_than_selective_simplest", "Sec. IV-C2: learning is sometimes worse than the "
          "selective-adjust heuristic (simplest scenario)", "sometimes worse",
          "waste % of learning minus the better selective arm, per team", f"WASTE_EFFECT = {WASTE_EFFECT:g}",
          "bootstrap interval of the difference vs the smallest effect; in some team",
          "mode=learn and selective runs", learning_worse_than_selective("simplest"),
          cells("simplest", arms=("learn", "heuristic"))),
    Claim("learning_worse_than_selective_extended", "Sec. IV-C2: learning is sometimes worse than the "
          "selective-adjust heuristic (extended scenario)", "sometimes worse",
          "busy robots of learning minus the selective arm, per team size", f"BUSY_EFFECT = {BUSY_EFFECT:g}",
          "bootstrap interval of the difference vs the smallest effect; at some team size",
          "mode=learn and selective runs, scenario=extended", learning_worse_than_selective("extended"),
          cells("extended", arms=("learn", "heuristic"))),
    Claim("fig4_tracked", "Fig. 4: with 3-12 robots almost all the 3 targets are tracked, in every mode", "~3",
          "mean tracked targets per arm and team size", f"TRACKED_ALL = {TRACKED_ALL:g}",
          "each bootstrap interval vs the threshold", "scenario=extended runs",
          every_arm_at_least("tracked_targets", TRACKED_ALL, 2, "extended"), cells("extended")),
    Claim("fig4_similar", "Fig. 4: the tracked targets are quite similar in the four control modes", "similar",
          "tracked targets of the most minus the least tracking arm, per team size",
          f"TRACKED_SIMILAR = {TRACKED_SIMILAR:g}", "bootstrap interval of the difference vs the threshold, at "
          "every team size", "two or more arms, scenario=extended", per_team_size(tracked_similar), cells("extended")),
    Claim("fig5_apf_busiest", "Fig. 5: pure APF requires more robots than the heuristics and learning", "more",
          "busy robots of APF minus the busiest other arm, per team size", f"BUSY_EFFECT = {BUSY_EFFECT:g}",
          "bootstrap interval of the difference vs the smallest effect, at every team size",
          "mode=apf and heuristic runs, scenario=extended", per_team_size(apf_busiest), cells("extended")),
    Claim("fig5_learning_busy", "Fig. 5: learning is as good as the all-adjust and selective-adjust heuristics",
          "as good", "busy robots of learning minus the heuristics' (pooled), per team size",
          f"BUSY_EFFECT = {BUSY_EFFECT:g}", "bootstrap interval within +- the smallest effect (equivalence), at "
          "every team size", "mode=learn and heuristic runs, scenario=extended", per_team_size(learning_busy),
          cells("extended", arms=("learn", "heuristic"))),
)  # fmt: skip
"""every claim the report decides, in the report's order (docs/spec.md's inventory maps the paper's words
to these ids)"""


_COORDINATION = (
    "under the default model both learners rarely end with equal weights, so coordination has little to "
    "remove; of the mechanism study's rows only the slowest turn (behaviour.max_turn_rate=pi/4) doubles the "
    "uncoordinated share, and the contrast stays under the paper's"
)
MECHANISMS: dict[str, str] = {
    "tracker_heterogeneous": "two robots that both stay waste alike whatever their speeds, so nothing lets the "
    "faster one win a 'struggle for tracking'; none of the four pre-registered mechanisms (inertia, body "
    "contact, first-arrival credit, speed-dependent decision timing) lifts its share above about 50%",
    "fig2_weight_gap": "no mechanism of the study separates the two teams' weight differences (one row of 18 "
    "clear of no gap, what chance gives)",
    "fig2_coordination_contrast": _COORDINATION,
    **{f"coordination_{what}_{team}": _COORDINATION for what in ("waste", "tracking") for team in TEAMS},
}
"""what docs/model.md's mechanism study (``pipelines.mechanisms``) found for the claims that do not
reproduce: the report's abstract gives it beside each such claim"""

ALPHA = 0.05
"""the chance, over every look of a protocol together, that an interval misses its quantity"""


def look_level(looks: int) -> float:
    """The confidence level of each look of a protocol that may look ``looks`` times at the same claim:
    Bonferroni, 1 - ALPHA / looks, so that the intervals of all its looks hold together with 95%
    whatever the stopping rule (one look: 95%)."""
    return 1 - ALPHA / looks


LOOK_GROWTH = 2
"""each look of the powered protocol has this many times the episodes of the one before"""


def look_sizes(first: int, cap: int) -> tuple[int, ...]:
    """The episodes per cell at which the powered protocol may look, fixed before it starts: the sweeps'
    ``first``, then LOOK_GROWTH times as many each look, and ``cap`` last (30, 60, 120, 240, 480, 800)."""
    sizes = [first]
    while sizes[-1] * LOOK_GROWTH < cap:
        sizes.append(sizes[-1] * LOOK_GROWTH)
    return tuple(sizes + [cap]) if cap > first else (first,)


def evaluate_claims(df: pd.DataFrame, looks: int = 1) -> list[tuple[Claim, Result | None]]:
    """Each claim with its result (None: its data are absent), its intervals at ``look_level(looks)``.
    ``df`` needs an ``arm`` column. The claims are the paper's, about its controllers: an outside policy's
    arm (mode=policy) is reported beside them, and is never a part of them."""
    df = df[~df["arm"].map(arm_mode).isin(OUTSIDE_MODES)] if not df.empty else df
    out = []
    with confidence(look_level(looks)):
        for claim in CLAIMS:
            result = claim.evaluate(df) if not df.empty else None
            if result is not None and result.verdict != UNDECIDED:  # decided: no episodes are needed
                result = replace(result, n_needed=math.nan, open_cells=())
            out.append((claim, result))
    return out


def _in_open_cells(result: Result, arm: str, n_robots: int) -> bool:
    return result.open_cells is None or any(
        (a is None or a == arm) and (n is None or n == n_robots) for a, n in result.open_cells
    )


def powered_plan(
    df: pd.DataFrame, cap: int, sizes: tuple[int, ...] | None = None
) -> tuple[dict[str, int], list[str]]:
    """Episodes each job (``df``'s ``job`` column) needs so that every claim using it is decided with 80%
    power (the observed variances) at the level of a protocol that looks at ``sizes`` (default: once, at
    95%), at most ``cap`` -- as the next of ``sizes`` above the job's episodes, where the next look decides
    what it can; and the claims that ``cap`` (or an effect at its threshold, which no n decides) may leave
    undecided. A claim about every team size raises only
    the sizes still undecided, and one about every arm only those arms."""
    sizes = sizes or (cap,)
    need: dict[tuple, float] = {}
    short = []
    keys = ["scenario", "team", "n_robots", "arm"]
    cells_present = [tuple(c) for c in df[keys].drop_duplicates().itertuples(index=False)]
    for claim, result in evaluate_claims(df, len(sizes)):
        if result is None or result.verdict != UNDECIDED:
            continue
        if not result.n_needed <= cap:
            short.append(f"{claim.paper} (needs {fmt_n(result.n_needed)} per cell, cap {cap})")
        for scenario, team, n_robots, arm in cells_present:
            if claim.uses(scenario, team, arm) and _in_open_cells(result, arm, int(n_robots)):
                cell = (scenario, team, n_robots, arm)
                need[cell] = max(need.get(cell, 0), result.n_needed)
    plan = {}
    for (*cell, job), g in df.groupby([*keys, "job"]):
        wanted = min(cap, need.get(tuple(cell), 0))
        if wanted > len(g):  # the next look: the next analysis may decide it sooner than the estimate says
            plan[job] = min((s for s in sizes if s > len(g)), default=cap)
    return plan, short


def fmt_n(n: float) -> str:
    """'1,568', or 'no n' for an effect at its threshold."""
    return (
        "no n (effect at the threshold)" if math.isinf(n) else f"{int(n):,}" if not math.isnan(n) else "n/a"
    )


__all__ = ["CLAIMS", "Claim", "Result", "evaluate_claims", "powered_plan"]
