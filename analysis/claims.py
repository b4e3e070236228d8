"""The paper's claims as data: each with its words, its number, the statistic we compute, the named
threshold and the statistical decision that gives its verdict. The report and the tests use this list only.

A verdict is a decision on a 95% interval (percentile bootstrap for means and differences, Wilson for
shares; ``analysis.stats``) against the claim's threshold:
- ``agrees``: the whole interval is on the claim's side of the threshold;
- ``differs``: the whole interval is on the other side;
- ``undecided``: the interval straddles the threshold, or there are too few episodes for one
  (``stats.MIN_EPISODES``). The detail then says the largest effect the data still allow.
Each detail also names the test and its p-value (Welch's t-test or a binomial test against the threshold).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pandas as pd

from analysis.stats import (
    MIN_EPISODES,
    binomial_test,
    difference_interval,
    has_interval,
    mean_interval,
    one_sample_t_test,
    share_interval,
    welch_t_test,
)

AGREES, DIFFERS, UNDECIDED = "agrees", "differs", "undecided"

# the named thresholds (the paper gives words; these are how we read them)
TRACK_ALL = 95.0
"""'every mode tracks the target ~98% of the time': each arm's mean track % at least this"""
APF_WASTE_FACTOR = 2.0
"""'pure APF waste is high, heuristics much lower': APF's waste above this times the worst heuristic's"""
RATIO_SPREAD = 5.0
"""'heuristics are sensitive to the ratio': best and worst heuristic arms differ by at least this (points)"""
LEARN_MARGIN = 2.0
"""'learning is as good as the heuristics': learning's waste at most this above the worst heuristic's"""
NONE_SHARE = 0.10
"""'with coordination, none equal-weight pairs': fewer than this share of trials end with equal weights"""
SOME_SHARE = 0.05
"""'without coordination, some equal-weight pairs': at least one, and not fewer than this share"""
WEIGHT_GAP = 0.0
"""'homogeneous teams learn larger weight differences': the gap (homogeneous - heterogeneous) above this"""
FASTER_TRACKER = 0.5
"""'the faster robot is the tracker in 60%': robot 0 the tracker in more than this share"""
EVEN_MARGIN = 0.15
"""'homogeneous: robot 0 is the tracker in 46.7%' (an even split): the share within 0.5 +- this"""
TRACKED_ALL = 2.7
"""'all modes track almost all of the 3 targets': each arm's mean tracked targets at least this"""
APF_BUSY_GAP = 0.0
"""'pure APF keeps more robots busy': APF's busy robots above the busiest other arm's by more than this"""
BUSY_MARGIN = 0.5
"""'learning is about as good as the heuristics' (busy robots): within this of the heuristics' mean"""


@dataclass(frozen=True)
class Result:
    """What a claim's evaluation found."""

    ours: str  # our numbers
    verdict: str  # AGREES, DIFFERS or UNDECIDED
    detail: str  # the test, its interval and p-value, and what the data still allow
    n: int = 0  # episodes in the smallest cell the claim uses
    n_needed: float = math.nan  # episodes per cell to decide it at 95% confidence and 80% power (inf: never)


Z_POWER = 1.959963984540054 + 0.8416212335729143
"""z of a two-sided 95% test plus z of 80% power: the effect must be this many standard errors away"""


def _at_least_min(n: float) -> float:
    """n rounded up, and never below MIN_EPISODES (fewer give no interval at all)."""
    return float(max(MIN_EPISODES, math.ceil(n))) if not math.isnan(n) else math.nan


def n_for_difference(a, b, effect: float) -> float:
    """Episodes per arm for a difference of means ``effect`` away from its threshold (observed variances)."""
    if not effect > 0:
        return math.inf
    var = np.var(a, ddof=1) + np.var(b, ddof=1) if min(len(a), len(b)) > 1 else math.nan
    return _at_least_min(Z_POWER**2 * var / effect**2 if var > 0 else 0.0)


def n_for_mean(values, effect: float) -> float:
    """Episodes for one mean ``effect`` away from its threshold."""
    if not effect > 0:
        return math.inf
    var = np.var(values, ddof=1) if len(values) > 1 else math.nan
    return _at_least_min(Z_POWER**2 * var / effect**2 if var > 0 else 0.0)


def n_for_share(share: float, bound: float) -> float:
    """Episodes for a share to be told from ``bound`` (the normal approximation of the binomial test)."""
    if share == bound:
        return math.inf
    z_a, z_b = 1.959963984540054, 0.8416212335729143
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
        kind = "heuristic" if arm.split()[0] in ("all", "selective") else arm
        return (cell_scenario == scenario and (team is None or cell_team == team)
                and ("any" in arms or kind in arms))  # fmt: skip

    return uses


# --- decisions ---------------------------------------------------------------------------------------------


def decide_at_least(low: float, high: float, bound: float) -> str:
    """The claim: the quantity is at least ``bound``."""
    if not has_interval(low):
        return UNDECIDED
    return AGREES if low >= bound else DIFFERS if high < bound else UNDECIDED


def decide_above(low: float, high: float, bound: float) -> str:
    """The claim: the quantity is greater than ``bound``."""
    if not has_interval(low):
        return UNDECIDED
    return AGREES if low > bound else DIFFERS if high < bound else UNDECIDED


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
    return f"; {text}" if has_interval(low) else "; no interval"


class Decision(NamedTuple):
    gap: float
    verdict: str
    detail: str
    n: int
    n_needed: float


def difference_decision(
    a, b, label: str, unit: str, decide, bound: float, allows, offset: float = 0.0, digits: int = 1,
    equivalence: bool = False,
) -> Decision:  # fmt: skip
    """The claim that mean(a) - mean(b) compares to ``bound`` as ``decide`` says (``equivalence``: lies
    within +-bound); ``allows(low, high)`` words what the interval still allows; Welch's test is of the
    gap = ``offset``."""
    gap, lo, hi = difference_interval(a, b)
    verdict = decide(lo, hi, bound)
    unit = f" {unit}" if unit else ""
    detail = (f"{label}: {_interval(gap, lo, hi, digits)}{unit}, Welch {_p(welch_p(a, b, offset))}"
              + _allows(verdict, lo, allows(lo, hi)))  # fmt: skip
    effect = bound - abs(gap) if equivalence else abs(gap - bound)
    return Decision(gap, verdict, detail, min(len(a), len(b)), n_for_difference(a, b, effect))


# --- selections ----------------------------------------------------------------------------------------


def _scenario(df: pd.DataFrame, name: str) -> pd.DataFrame:
    return df[df["scenario"] == name] if "scenario" in df else df[:0]


def _team(df: pd.DataFrame, team: str) -> pd.DataFrame:
    return df[df["team"] == team]


def heuristic_arms(df: pd.DataFrame) -> list[str]:
    return sorted(a for a in df["arm"].unique() if a.split()[0] in ("all", "selective"))


def _values(df: pd.DataFrame, arm: str, column: str) -> np.ndarray:
    return df.loc[df["arm"] == arm, column].to_numpy(float)


def _coordinated_learners(df: pd.DataFrame) -> pd.DataFrame:
    learn = df[(df["mode"] == "learn") & df["weight_diff_level"].notna()]
    return learn[learn["coordination"].astype(bool)]


# --- the claims ----------------------------------------------------------------------------------------


def every_arm_at_least(column: str, bound: float, digits: int, scenario: str):
    """Each arm's mean ``column`` is at least ``bound`` (the worst arm decides)."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        s = _scenario(df, scenario)
        if s.empty:
            return None
        groups = {a: g[column].to_numpy(float) for a, g in s.groupby("arm")}
        stats = {a: mean_interval(v) for a, v in groups.items()}
        verdicts = [decide_at_least(lo, hi, bound) for _, lo, hi in stats.values()]
        verdict = DIFFERS if DIFFERS in verdicts else UNDECIDED if UNDECIDED in verdicts else AGREES
        worst = min(stats, key=lambda a: stats[a][0])
        lowest = min((lo for _, lo, _ in stats.values() if has_interval(lo)), default=math.nan)
        detail = (f"worst arm {worst}: {_interval(*stats[worst], digits)}, one-sample t vs {bound:g}: "
                  f"{_p(one_sample_p(groups[worst], bound))}"
                  + _allows(verdict, lowest, f"the data allow a mean as low as {lowest:.{digits}f}"))  # fmt: skip
        needed = max(n_for_mean(v, abs(v.mean() - bound)) for v in groups.values())
        ours = ", ".join(f"{a} {m:.{digits}f}" for a, (m, _, _) in stats.items())
        return Result(ours, verdict, detail, min(len(v) for v in groups.values()), needed)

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


def versus_worst_heuristic(team: str, arm: str, judge):
    """A claim on ``arm``'s waste against the worst heuristic's: ``judge(*against_worst_heuristic(...))``."""

    def evaluate(df: pd.DataFrame) -> Result | None:
        found = against_worst_heuristic(df, team, arm)
        return None if found is None else judge(*found)

    return evaluate


def apf_far_above(t, heur, worst, apf, worst_v) -> Result:
    """APF's waste above APF_WASTE_FACTOR times the worst heuristic's."""
    d = difference_decision(
        apf, APF_WASTE_FACTOR * worst_v, f"APF - {APF_WASTE_FACTOR:g} x {worst}", "points", decide_above, 0.0,
        lambda lo, hi: f"the data allow APF as low as {lo:+.1f} points from {APF_WASTE_FACTOR:g}x",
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
            lambda lo, hi: f"the data allow a spread up to {hi:.1f} points", offset=RATIO_SPREAD,
        )  # fmt: skip
        return Result(f"range across ratios {d.gap:.1f} points", d.verdict, d.detail, d.n, d.n_needed)

    return evaluate


def learning_as_good(t, heur, worst, learn, worst_v) -> Result:
    """Learning's waste at most LEARN_MARGIN above the worst heuristic's."""
    d = difference_decision(
        learn, worst_v, f"learn - {worst}", f"points vs +{LEARN_MARGIN:g}", decide_at_most, LEARN_MARGIN,
        lambda lo, hi: f"the data allow learning up to {hi:+.1f} points worse", offset=LEARN_MARGIN,
    )  # fmt: skip
    pooled = np.concatenate([_values(t, a, "waste_pct") for a in heur])
    ours = f"learn {learn.mean():.1f}% vs heuristics up to {worst_v.mean():.1f}% (mean {pooled.mean():.1f}%)"
    return Result(ours, d.verdict, d.detail, d.n, d.n_needed)


def equal_weight_flags(df: pd.DataFrame, coordination: bool) -> np.ndarray:
    """One flag per learning trial of the simplest scenario, with or without coordination: it ended with
    equal weights in (1,1)."""
    s = _scenario(df, "simplest")
    learn = s[(s["mode"] == "learn") & s["weight_diff_level"].notna()]
    part = learn[learn["coordination"].astype(bool) == coordination]
    return (part["weight_diff_level"] == 0).to_numpy()


def equal_weights(coordination: bool):
    def evaluate(df: pd.DataFrame) -> Result | None:
        flags = equal_weight_flags(df, coordination)
        if flags.size == 0:
            return None
        share, lo, hi = share_interval(flags)
        k, n = int(flags.sum()), flags.size
        if coordination:
            verdict = decide_at_most(lo, hi, NONE_SHARE)
            detail = (f"Wilson {_interval(share, lo, hi, 0, 100)} % vs under {100 * NONE_SHARE:g}%, binomial "
                      f"{_p(binomial_p(k, n, NONE_SHARE))}"
                      + _allows(verdict, lo, f"the data allow up to {100 * hi:.0f}% equal"))  # fmt: skip
        else:
            verdict = (AGREES if k > 0 and has_interval(lo) and hi >= SOME_SHARE else
                       DIFFERS if has_interval(lo) and hi < SOME_SHARE else UNDECIDED)  # fmt: skip
            detail = (f"{k} of {n}, Wilson {_interval(share, lo, hi, 0, 100)} %, binomial vs {100 * SOME_SHARE:g}%: "
                      f"{_p(binomial_p(k, n, SOME_SHARE))}"
                      + _allows(verdict, lo, f"the data allow up to {100 * hi:.0f}% equal"))  # fmt: skip
        needed = n_for_share(share, NONE_SHARE if coordination else SOME_SHARE)
        return Result(f"{100 * share:.0f}% of trials equal ({k} of {n})", verdict, detail, n, needed)

    return evaluate


def weight_gap(df: pd.DataFrame) -> Result | None:
    lc = _coordinated_learners(_scenario(df, "simplest"))
    by_team = (
        {t: g["weight_diff"].to_numpy(float) for t, g in lc.groupby("team")} if "weight_diff" in lc else {}
    )
    if not {"homogeneous", "heterogeneous"} <= set(by_team):
        return None
    hom, het = by_team["homogeneous"], by_team["heterogeneous"]
    d = difference_decision(
        hom, het, "gap", "", decide_above, WEIGHT_GAP,
        lambda lo, hi: f"the data allow a gap from {lo:+.2f} to {hi:+.2f}", digits=2,
    )  # fmt: skip
    return Result(
        f"mean difference {hom.mean():.2f} vs {het.mean():.2f}", d.verdict, d.detail, d.n, d.n_needed
    )


def tracker_share(team: str):
    def evaluate(df: pd.DataFrame) -> Result | None:
        t = _team(_coordinated_learners(_scenario(df, "simplest")), team)
        if t.empty:
            return None
        flags = (t["tracker"] == 0).to_numpy()
        share, lo, hi = share_interval(flags)
        k, n = int(flags.sum()), flags.size
        if team == "heterogeneous":
            verdict = decide_above(lo, hi, FASTER_TRACKER)
            test = f"binomial vs {100 * FASTER_TRACKER:g}%: {_p(binomial_p(k, n, FASTER_TRACKER))}"
            allows = f"the data allow a share up to {100 * hi:.0f}%"
        else:
            verdict = decide_within(lo, hi, 0.5 - EVEN_MARGIN, 0.5 + EVEN_MARGIN)
            test = (
                f"equivalence to 50% +- {100 * EVEN_MARGIN:g}; binomial vs 50%: {_p(binomial_p(k, n, 0.5))}"
            )
            allows = f"the data allow {100 * lo:.0f}-{100 * hi:.0f}%"
        detail = (f"Wilson {_interval(share, lo, hi, 0, 100)} %, n = {n}, {test}"
                  + _allows(verdict, lo, allows))  # fmt: skip
        if team == "heterogeneous":
            needed = n_for_share(share, FASTER_TRACKER)
        else:  # equivalence: the share must be EVEN_MARGIN - |share - 0.5| from the nearer bound
            effect = EVEN_MARGIN - abs(share - 0.5)
            needed = (
                _at_least_min((Z_POWER * math.sqrt(share * (1 - share)) / effect) ** 2)
                if effect > 0
                else math.inf
            )
        return Result(f"{100 * share:.0f}% ({k} of {n})", verdict, detail, n, needed)

    return evaluate


def apf_busiest(df: pd.DataFrame) -> Result | None:
    e = _scenario(df, "extended")
    heur = heuristic_arms(e) if not e.empty else []
    if e.empty or "apf" not in set(e["arm"]) or not heur:
        return None
    others = [a for a in e["arm"].unique() if a != "apf"]
    busiest = max(others, key=lambda a: _values(e, a, "busy_robots").mean())
    apf, other = _values(e, "apf", "busy_robots"), _values(e, busiest, "busy_robots")
    d = difference_decision(
        apf, other, f"APF - {busiest}", "robots", decide_above, APF_BUSY_GAP,
        lambda lo, hi: f"the data allow APF up to {hi:+.2f} robots above", digits=2,
    )  # fmt: skip
    means = e.groupby("arm")["busy_robots"].mean()
    return Result(", ".join(f"{a} {v:.2f}" for a, v in means.items()), d.verdict, d.detail, d.n, d.n_needed)


def learning_busy(df: pd.DataFrame) -> Result | None:
    e = _scenario(df, "extended")
    heur = heuristic_arms(e) if not e.empty else []
    if e.empty or "learn" not in set(e["arm"]) or not heur:
        return None
    learn = _values(e, "learn", "busy_robots")
    pooled = np.concatenate([_values(e, a, "busy_robots") for a in heur])
    d = difference_decision(
        learn, pooled, "learn - heuristics", f"robots, equivalence to +-{BUSY_MARGIN:g}",
        lambda lo, hi, bound: decide_within(lo, hi, -bound, bound), BUSY_MARGIN,
        lambda lo, hi: f"the data allow {lo:+.2f} to {hi:+.2f}", digits=2, equivalence=True,
    )  # fmt: skip
    ours = f"learn {learn.mean():.2f} vs heuristics mean {pooled.mean():.2f} ({d.gap:+.2f})"
    return Result(ours, d.verdict, d.detail, d.n, d.n_needed)


CLAIMS: tuple[Claim, ...] = (
    Claim("simplest_tracking", "Simplest: every mode tracks the target ~98% of the time", "~98%",
          "mean track % per arm", f"TRACK_ALL = {TRACK_ALL:g}", "each arm's bootstrap interval vs the threshold",
          "scenario=simplest runs", every_arm_at_least("track_pct", TRACK_ALL, 1, "simplest"), cells("simplest")),
    *(c for team in ("homogeneous", "heterogeneous") for c in (
        Claim(f"fig3_apf_{team}", f"Fig. 3 ({team}): pure APF waste is high, heuristics much lower",
              "APF ~90%, heuristics 10-40%", "waste % of APF minus APF_WASTE_FACTOR x the worst heuristic's",
              f"APF_WASTE_FACTOR = {APF_WASTE_FACTOR:g}", "bootstrap interval of the difference vs 0",
              f"mode=apf and mode=all or selective runs, team={team}", versus_worst_heuristic(team, "apf", apf_far_above),
              cells("simplest", team, ("apf", "heuristic"))),
        Claim(f"fig3_ratio_{team}", f"Fig. 3 ({team}): heuristics are sensitive to the ratio",
              "waste varies with the ratio", "waste % of the worst minus the best heuristic arm",
              f"RATIO_SPREAD = {RATIO_SPREAD:g}", "bootstrap interval of the difference vs the threshold",
              f"two or more heuristic arms, team={team}", ratio_sensitivity(team), cells("simplest", team, ("heuristic",))),
        Claim(f"fig3_learning_{team}", f"Fig. 3 ({team}): learning is as good as the heuristics"
              + (" (paper: slightly better than the heuristics)" if team == "heterogeneous" else ""),
              "learning within the heuristics' range", "waste % of learning minus the worst heuristic's",
              f"LEARN_MARGIN = {LEARN_MARGIN:g}", "bootstrap interval of the difference vs the margin",
              f"mode=learn and heuristic runs, team={team}", versus_worst_heuristic(team, "learn", learning_as_good),
              cells("simplest", team, ("learn", "heuristic"))),
    )),
    Claim("fig2_coordination_none_equal", "Fig. 2: with coordination, none equal-weight pairs in (1,1)", "0 of 30",
          "share of coordinated learning trials ending with equal weights in (1,1)", f"NONE_SHARE = {NONE_SHARE:g}",
          "Wilson interval vs the threshold", "mode=learn runs (2 robots)", equal_weights(True),
          cells("simplest", arms=("learn",))),
    Claim("fig2_no_coordination_some_equal", "Fig. 2: without coordination, some equal-weight pairs in (1,1)",
          "some of 30", "share of uncoordinated trials ending with equal weights", f"SOME_SHARE = {SOME_SHARE:g}",
          "at least one, and a Wilson interval reaching the threshold", "mode=learn_nc runs (2 robots)",
          equal_weights(False), cells("simplest", arms=("learn (no coord)",))),
    Claim("fig2_weight_gap", "Fig. 2: homogeneous teams learn larger weight differences than heterogeneous ones",
          "larger", "mean weight difference in (1,1), homogeneous minus heterogeneous",
          f"WEIGHT_GAP = {WEIGHT_GAP:g}", "bootstrap interval of the difference vs 0",
          "mode=learn runs of both teams", weight_gap, cells("simplest", arms=("learn",))),
    Claim("tracker_heterogeneous", "heterogeneous: robot 0 (30% faster) is the tracker in 60.0% of trials",
          "60%", "share of trials in which robot 0 is the tracker", f"FASTER_TRACKER = {FASTER_TRACKER:g}",
          "Wilson interval above the threshold", "mode=learn runs, team=heterogeneous",
          tracker_share("heterogeneous"), cells("simplest", "heterogeneous", ("learn",))),
    Claim("tracker_homogeneous", "homogeneous: robot 0 is the tracker in 46.7% of trials", "46.7%",
          "share of trials in which robot 0 is the tracker", f"EVEN_MARGIN = {EVEN_MARGIN:g}",
          "Wilson interval within 50% +- the margin (equivalence)", "mode=learn runs, team=homogeneous",
          tracker_share("homogeneous"), cells("simplest", "homogeneous", ("learn",))),
    Claim("fig4_tracked", "Fig. 4: with 3-12 robots all modes track almost all of the 3 targets", "~3",
          "mean tracked targets per arm", f"TRACKED_ALL = {TRACKED_ALL:g}",
          "each arm's bootstrap interval vs the threshold", "scenario=extended runs",
          every_arm_at_least("tracked_targets", TRACKED_ALL, 2, "extended"), cells("extended")),
    Claim("fig5_apf_busiest", "Fig. 5: pure APF keeps more robots busy than the heuristics and learning", "more",
          "busy robots of APF minus the busiest other arm", f"APF_BUSY_GAP = {APF_BUSY_GAP:g}",
          "bootstrap interval of the difference vs 0", "mode=apf and heuristic runs, scenario=extended",
          apf_busiest, cells("extended")),
    Claim("fig5_learning_busy", "Fig. 5: learning is about as good as the heuristics", "about equal",
          "busy robots of learning minus the heuristics' (pooled)", f"BUSY_MARGIN = {BUSY_MARGIN:g}",
          "bootstrap interval within +- the margin (equivalence)", "mode=learn and heuristic runs, scenario=extended",
          learning_busy, cells("extended", arms=("learn", "heuristic"))),
)  # fmt: skip
"""every claim the report decides, in the report's order"""


def evaluate_claims(df: pd.DataFrame) -> list[tuple[Claim, Result | None]]:
    """Each claim with its result (None: its data are absent). ``df`` needs an ``arm`` column."""
    out = []
    for claim in CLAIMS:
        out.append((claim, claim.evaluate(df) if not df.empty else None))
    return out


def powered_plan(df: pd.DataFrame, cap: int) -> tuple[dict[str, int], list[str]]:
    """Episodes each job (``df``'s ``job`` column) needs so that every claim using it is decided at 95%
    confidence and 80% power (the observed variances), at most ``cap``; and the claims that ``cap`` (or an
    effect at its threshold, which no n decides) leaves undecided."""
    need: dict[tuple[str, str, str], float] = {}
    short = []
    cells_present = [
        tuple(c) for c in df[["scenario", "team", "arm"]].drop_duplicates().itertuples(index=False)
    ]
    for claim, result in evaluate_claims(df):
        if result is None or result.verdict != UNDECIDED:
            continue
        if not result.n_needed <= cap:
            short.append(f"{claim.paper} (needs {fmt_n(result.n_needed)} per cell, cap {cap})")
        for cell in cells_present:
            if claim.uses(*cell):
                need[cell] = max(need.get(cell, 0), result.n_needed)
    plan = {}
    for (scenario, team, arm, job), g in df.groupby(["scenario", "team", "arm", "job"]):
        wanted = need.get((scenario, team, arm), 0)
        if wanted > len(g):
            plan[job] = int(min(cap, wanted))
    return plan, short


def fmt_n(n: float) -> str:
    """'1,568', or 'no n' for an effect at its threshold."""
    return (
        "no n (effect at the threshold)" if math.isinf(n) else f"{int(n):,}" if not math.isnan(n) else "n/a"
    )


__all__ = ["CLAIMS", "Claim", "Result", "evaluate_claims", "powered_plan"]
