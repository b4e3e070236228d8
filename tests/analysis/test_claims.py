"""The paper's claims that this model reproduces, at small scale (10 episodes x 5000 steps), asserted on
the episode table: a change that breaks the science fails here. Claims it does not reproduce yet
(docs/model.md) are not asserted."""

import pandas as pd
import pytest

from museum.analysis.arms import arm
from museum.analysis.claims import evaluate_claims
from museum.config import AdjustMode, ApfMode, Config, LearnMode, RecordConfig, ScenarioConfig, TeamConfig
from museum.jobs.job import run_job

ARMS = {
    "apf": ApfMode(),
    "all 0.95": AdjustMode(name="all", ratio=0.95),
    "all 0.8": AdjustMode(name="all", ratio=0.8),
    "selective 0.1": AdjustMode(name="selective", ratio=0.1),
    "selective 0.5": AdjustMode(name="selective", ratio=0.5),
    "learn": LearnMode(),
}


def table(scenario: ScenarioConfig, arms: dict, team: TeamConfig) -> pd.DataFrame:
    rows = []
    for mode in arms.values():
        cfg = Config(mode=mode, scenario=scenario, team=team, episodes=10, steps=5000, progress=False,
                     record=RecordConfig(format="none"))  # fmt: skip
        rows += run_job(cfg, None)
    df = pd.DataFrame(rows)
    df["arm"] = df.apply(arm, axis=1)
    return df


@pytest.fixture(scope="module", params=["homogeneous", "heterogeneous"])
def simplest(request):
    team = TeamConfig(name=request.param, lead_speed_factor=1.3 if request.param == "heterogeneous" else 1.0)
    return table(ScenarioConfig(), ARMS, team)


@pytest.fixture(scope="module")
def extended():
    arms = {k: ARMS[k] for k in ("apf", "all 0.8", "selective 0.5", "learn")}
    return table(ScenarioConfig(name="extended", arena=6.0, n_robots=9, n_targets=3), arms, TeamConfig())


def test_every_mode_tracks_the_target(simplest):
    assert simplest.groupby("arm")["track_pct"].mean().min() >= 95


def test_apf_wastes_far_more_than_the_heuristics(simplest):
    waste = simplest.groupby("arm")["waste_pct"].mean()
    heuristics = waste.drop(["apf", "learn"])
    assert waste["apf"] > 80 and waste["apf"] > 2.5 * heuristics.max()


def test_heuristics_are_sensitive_to_the_ratio(simplest):
    waste = simplest.groupby("arm")["waste_pct"].mean()
    assert waste["selective 0.5"] - waste["selective 0.1"] >= 4


def test_learning_is_about_as_good_as_the_heuristics(simplest):
    waste = simplest.groupby("arm")["waste_pct"].mean()
    heuristics = waste.drop(["apf", "learn"])
    assert waste["learn"] <= heuristics.max() + 3
    verdicts = {claim.id: result.verdict for claim, result in evaluate_claims(simplest) if result}
    team = simplest["team"].iloc[0]
    assert verdicts[f"fig3_apf_{team}"] == "agrees"


def test_extended_all_targets_tracked_and_apf_keeps_most_robots_busy(extended):
    tracked = extended.groupby("arm")["tracked_targets"].mean()
    busy = extended.groupby("arm")["busy_robots"].mean()
    assert tracked.min() >= 2.6
    assert busy["apf"] > busy.drop("apf").max() + 1
    assert abs(busy["learn"] - busy[["all 0.8", "selective 0.5"]].mean()) <= 0.8


def test_an_outside_policys_arm_is_never_part_of_the_papers_claims(extended):
    """The claims are about the paper's controllers: an arm of mode=policy beside them -- here one that
    tracks nothing, which would make 'every mode tracks' and 'quite similar in the modes' differ -- leaves
    every verdict as it was."""
    idle = extended[extended["arm"] == "apf"].assign(
        mode="policy",
        policy_factory="museum.policies:idle",
        arm="policy:idle",
        tracked_targets=0.0,
        busy_robots=0.0,
    )
    verdicts = [(c.id, r and r.verdict) for c, r in evaluate_claims(extended)]
    assert [(c.id, r and r.verdict) for c, r in evaluate_claims(pd.concat([extended, idle]))] == verdicts
