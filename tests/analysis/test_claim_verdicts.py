"""Every claim of analysis.claims decided on small synthetic episode tables, three ways: one table that must
give 'agrees', one 'differs', one 'undecided' -- so inverting any verdict, or moving a threshold across
the data, fails a test."""

import numpy as np
import pandas as pd
import pytest

from museum.analysis.arms import arm
from museum.analysis.claims import AGREES, CLAIMS, DIFFERS, UNDECIDED, evaluate_claims

MODES = {"apf": ("apf", None, None), "all 0.8": ("all", 0.8, None), "selective 0.1": ("selective", 0.1, None),
         "selective 0.5": ("selective", 0.5, None), "learn": ("learn", None, True),
         "learn (no coord)": ("learn", None, False)}  # fmt: skip


KEYS = {"apf": "apf", "all_0_8": "all 0.8", "selective_0_1": "selective 0.1", "selective_0_5": "selective 0.5",
        "learn": "learn", "learn__no_coord": "learn (no coord)"}  # fmt: skip
"""keyword of each arm label in table(...)"""


def normal(mean: float, sd: float, n: int = 30, seed: int = 0) -> np.ndarray:
    """n values with exactly this mean and (population) standard deviation."""
    z = np.random.default_rng(seed).standard_normal(n)
    return mean + sd * (z - z.mean()) / (z.std() or 1.0)


def flags(k: int, n: int) -> np.ndarray:
    return np.array([1] * k + [0] * (n - k))


def table(scenario="simplest", team="homogeneous", n_robots=2, **columns_by_arm) -> pd.DataFrame:
    """Rows of the given arms: ``arm_label={"waste_pct": values, ...}`` (arm labels with spaces as '_')."""
    rows = []
    for key, columns in columns_by_arm.items():
        mode, ratio, coordination = MODES[KEYS[key]]
        n = len(next(iter(columns.values())))
        for k in range(n):
            row = {"scenario": scenario, "team": team, "n_robots": n_robots, "mode": mode, "ratio": ratio,
                   "coordination": coordination, "episode": k, "track_pct": 98.0, "waste_pct": 20.0,
                   "tracked_targets": 2.95, "busy_robots": 4.0, "weight_diff_level": np.nan, "weight_diff": np.nan,
                   "tracker": np.nan}  # fmt: skip
            if mode == "learn":
                row.update(weight_diff_level=2, weight_diff=2.0, tracker=1)
            row.update({c: v[k] for c, v in columns.items()})
            rows.append(row)
    df = pd.DataFrame(rows)
    df["arm"] = df.apply(arm, axis=1)
    return df


def learners(team: str, coordination: bool = True, **columns) -> pd.DataFrame:
    key = "learn" if coordination else "learn__no_coord"
    return table(team=team, **{key: columns})


def both_teams(hom: np.ndarray, het: np.ndarray) -> pd.DataFrame:
    return pd.concat([learners("homogeneous", weight_diff=hom), learners("heterogeneous", weight_diff=het)])


def equal_pairs(free: tuple[int, int], coord: tuple[int, int]) -> pd.DataFrame:
    """Learners without and with coordination: (equal-weight trials, trials) of each."""
    return pd.concat([learners("homogeneous", False, weight_diff_level=2 * (1 - flags(*free))),
                      learners("homogeneous", weight_diff_level=2 * (1 - flags(*coord)))])  # fmt: skip


def levels(*counts: int) -> np.ndarray:
    """Weight-difference levels: ``counts[k]`` trials at level k."""
    return np.concatenate([np.full(c, k) for k, c in enumerate(counts)])


def waste(team="homogeneous", **arms) -> pd.DataFrame:
    return table(team=team, **{a: {"waste_pct": v} for a, v in arms.items()})


def track(team="homogeneous", **arms) -> pd.DataFrame:
    return table(team=team, **{a: {"track_pct": v} for a, v in arms.items()})


def extended(column: str, n_robots: int = 3, **arms) -> pd.DataFrame:
    return table(scenario="extended", n_robots=n_robots, **{a: {column: v} for a, v in arms.items()})


CASES = {
    "simplest_tracking": {
        AGREES: table(apf={"track_pct": normal(98, 0.5)}, learn={"track_pct": normal(99, 0.5)}),
        DIFFERS: table(apf={"track_pct": normal(98, 0.5)}, learn={"track_pct": normal(90, 0.5)}),
        UNDECIDED: table(apf={"track_pct": normal(98, 0.5)}, learn={"track_pct": normal(96, 3)}),
    },
    **{
        f"coordination_waste_{team}": {
            AGREES: waste(team, learn__no_coord=normal(20, 1), learn=normal(15, 1)),
            DIFFERS: waste(team, learn__no_coord=normal(15, 1, seed=1), learn=normal(15, 1, seed=2)),
            UNDECIDED: waste(
                team, learn__no_coord=normal(17, 4, 10, seed=1), learn=normal(15, 4, 10, seed=2)
            ),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    **{
        f"coordination_tracking_{team}": {
            AGREES: track(team, learn=normal(99, 0.3), learn__no_coord=normal(96, 0.3)),
            DIFFERS: track(team, learn=normal(98, 0.3, seed=1), learn__no_coord=normal(98, 0.3, seed=2)),
            UNDECIDED: track(
                team, learn=normal(99, 2, 10, seed=1), learn__no_coord=normal(98, 2, 10, seed=2)
            ),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    "fig2_coordination_contrast": {
        AGREES: equal_pairs((30, 100), (0, 100)),
        DIFFERS: equal_pairs((2, 200), (2, 200)),
        UNDECIDED: equal_pairs((4, 30), (0, 30)),
    },
    "fig2_coordination_none_equal": {
        AGREES: learners("homogeneous", weight_diff_level=2 * (1 - flags(0, 60))),
        DIFFERS: learners("homogeneous", weight_diff_level=2 * (1 - flags(30, 60))),
        UNDECIDED: learners("homogeneous", weight_diff_level=2 * (1 - flags(3, 30))),
    },
    "fig2_no_coordination_some_equal": {
        AGREES: learners("homogeneous", False, weight_diff_level=2 * (1 - flags(10, 60))),
        DIFFERS: learners("homogeneous", False, weight_diff_level=2 * (1 - flags(0, 300))),
        UNDECIDED: learners("homogeneous", False, weight_diff_level=2 * (1 - flags(0, 30))),
    },
    **{
        f"fig2_various_levels_{team}": {
            AGREES: learners(team, weight_diff_level=levels(0, 30, 30)),
            DIFFERS: learners(team, weight_diff_level=levels(0, 0, 200)),
            UNDECIDED: learners(team, weight_diff_level=levels(0, 3, 27)),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    "fig2_weight_gap": {
        AGREES: both_teams(normal(2.0, 0.3), normal(1.0, 0.3)),
        DIFFERS: both_teams(normal(1.5, 0.3, seed=1), normal(1.5, 0.3, seed=2)),
        UNDECIDED: both_teams(normal(1.8, 1.0, seed=1), normal(1.5, 1.0, seed=2)),
    },
    "tracker_heterogeneous": {
        AGREES: learners("heterogeneous", tracker=1 - flags(48, 60)),
        DIFFERS: learners("heterogeneous", tracker=1 - flags(12, 60)),
        UNDECIDED: learners("heterogeneous", tracker=1 - flags(16, 30)),
    },
    "tracker_homogeneous": {
        AGREES: learners("homogeneous", tracker=1 - flags(100, 200)),
        DIFFERS: learners("homogeneous", tracker=1 - flags(54, 60)),
        UNDECIDED: learners("homogeneous", tracker=1 - flags(5, 10)),
    },
    **{
        f"fig3_apf_{team}": {
            AGREES: waste(team, apf=normal(90, 2), all_0_8=normal(20, 2), selective_0_1=normal(10, 2)),
            DIFFERS: waste(team, apf=normal(50, 2), all_0_8=normal(40, 2), selective_0_1=normal(10, 2)),
            UNDECIDED: waste(
                team, apf=normal(60, 10, 10), all_0_8=normal(30, 5, 10), selective_0_1=normal(10, 2)
            ),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    **{
        f"fig3_ratio_{team}": {
            AGREES: waste(team, selective_0_1=normal(10, 1), selective_0_5=normal(30, 1)),
            DIFFERS: waste(team, selective_0_1=normal(20, 1), selective_0_5=normal(21, 1)),
            UNDECIDED: waste(team, selective_0_1=normal(20, 5, 10), selective_0_5=normal(25, 5, 10)),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    **{
        f"fig3_learning_{team}": {
            AGREES: waste(team, selective_0_1=normal(20, 1), learn=normal(15, 1)),
            DIFFERS: waste(team, selective_0_1=normal(20, 1), learn=normal(40, 1)),
            UNDECIDED: waste(team, selective_0_1=normal(20, 4), learn=normal(22, 4)),
        }
        for team in ("homogeneous", "heterogeneous")
    },
    "fig3_learning_better_heterogeneous": {
        AGREES: waste("heterogeneous", selective_0_1=normal(20, 1), learn=normal(15, 1)),
        DIFFERS: waste("heterogeneous", selective_0_1=normal(20, 1, seed=1), learn=normal(20, 1, seed=2)),
        UNDECIDED: waste("heterogeneous", selective_0_1=normal(20, 4, seed=1), learn=normal(19, 4, seed=2)),
    },
    "learning_worse_than_selective_simplest": {
        AGREES: waste(selective_0_1=normal(10, 1), learn=normal(15, 1)),
        DIFFERS: waste(selective_0_1=normal(10, 1, seed=1), learn=normal(10, 1, seed=2)),
        UNDECIDED: waste(selective_0_1=normal(10, 4, 10, seed=1), learn=normal(12, 4, 10, seed=2)),
    },
    "learning_worse_than_selective_extended": {
        AGREES: extended("busy_robots", selective_0_5=normal(4, 0.1), learn=normal(5, 0.1)),
        DIFFERS: extended("busy_robots", selective_0_5=normal(4, 0.1, seed=1), learn=normal(4, 0.1, seed=2)),
        UNDECIDED: extended(
            "busy_robots", selective_0_5=normal(4, 1, 10, seed=1), learn=normal(4.5, 1, 10, seed=2)
        ),
    },
    "fig4_tracked": {
        AGREES: extended("tracked_targets", apf=normal(2.95, 0.02), learn=normal(2.9, 0.02)),
        DIFFERS: extended("tracked_targets", apf=normal(2.95, 0.02), learn=normal(2.0, 0.05)),
        UNDECIDED: extended("tracked_targets", apf=normal(2.95, 0.02), learn=normal(2.7, 0.1)),
    },
    "fig4_similar": {
        AGREES: extended("tracked_targets", apf=normal(2.95, 0.02), learn=normal(2.93, 0.02)),
        DIFFERS: extended("tracked_targets", apf=normal(2.95, 0.02), learn=normal(2.5, 0.02)),
        UNDECIDED: extended("tracked_targets", apf=normal(2.95, 0.1, 10), learn=normal(2.8, 0.1, 10)),
    },
    "fig5_apf_busiest": {
        AGREES: extended("busy_robots", apf=normal(8, 0.3), all_0_8=normal(4, 0.3), learn=normal(4.5, 0.3)),
        DIFFERS: extended("busy_robots", apf=normal(4, 0.3), all_0_8=normal(6, 0.3), learn=normal(4.5, 0.3)),
        UNDECIDED: extended("busy_robots", apf=normal(5.5, 1, seed=1), all_0_8=normal(5, 1, seed=2)),
    },
    "fig5_learning_busy": {
        AGREES: extended("busy_robots", all_0_8=normal(4, 0.1), learn=normal(4.05, 0.1)),
        DIFFERS: extended("busy_robots", all_0_8=normal(4, 0.1), learn=normal(6, 0.1)),
        UNDECIDED: extended(
            "busy_robots", all_0_8=normal(4, 1, 10, seed=1), learn=normal(4.5, 1, 10, seed=2)
        ),
    },
}


def result_of(claim_id: str, frame: pd.DataFrame):
    return dict((c.id, r) for c, r in evaluate_claims(frame))[claim_id]


@pytest.mark.parametrize("claim_id, verdict", [(c, v) for c in CASES for v in (AGREES, DIFFERS, UNDECIDED)])
def test_each_claim_gives_each_verdict_on_its_table(claim_id, verdict):
    result = result_of(claim_id, CASES[claim_id][verdict])
    assert result is not None, f"{claim_id}: found no data in its table"
    assert result.verdict == verdict, result
    assert "p = " in result.detail or "p n/a" in result.detail  # the test is named with its p-value
    if verdict != AGREES:
        assert "the data allow" in result.detail  # and what the data still allow


def test_every_claim_has_its_three_tables():
    assert set(CASES) == {c.id for c in CLAIMS}
    assert len({c.paper for c in CLAIMS}) == len(CLAIMS)


def test_too_few_episodes_are_undecided_for_every_claim():
    for claim_id, tables in CASES.items():
        few = tables[AGREES].groupby("arm").head(3)  # 3 episodes per arm: no interval
        result = result_of(claim_id, few)
        assert result is None or result.verdict == UNDECIDED, (claim_id, result)


def test_a_claim_without_its_data_is_missing_not_decided():
    from museum.analysis.report import claims

    missing: list[str] = []
    decided = claims(waste(apf=normal(90, 2), selective_0_1=normal(10, 2)), missing)
    ids = {c.paper for c in CLAIMS}
    assert {d[0] for d in decided} | {m.split(": needs")[0] for m in missing} == ids
    assert any("Fig. 4" in m for m in missing) and not any("Fig. 4" in d[0] for d in decided)


@pytest.mark.parametrize(
    "claim_id, frame",
    [
        ("fig5_learning_busy", extended("busy_robots", all_0_8=normal(4, 0.1), learn=normal(2, 0.1))),
        ("tracker_homogeneous", learners("homogeneous", tracker=1 - flags(6, 60))),
    ],
)
def test_equivalence_claims_differ_on_the_other_side_too(claim_id, frame):
    assert result_of(claim_id, frame).verdict == DIFFERS


def test_episodes_needed_by_hand():
    from museum.analysis.claims import n_for_difference, n_for_mean, n_for_share

    a, b = normal(1.0, 0.9, 10), normal(0.0, 0.9, 10)  # sample variance 0.81 * 10 / 9 = 0.9
    assert n_for_difference(a, b, 1.0) == np.ceil((1.959964 + 0.841621) ** 2 * (0.9 + 0.9))  # 15
    assert n_for_mean(a, 0.5) == np.ceil((1.959964 + 0.841621) ** 2 * 0.9 / 0.25)  # 29
    assert n_for_share(0.6, 0.5) == 194  # (1.96 * 0.5 + 0.8416 * sqrt(0.24)) ** 2 / 0.1 ** 2
    assert n_for_share(0.5, 0.5) == np.inf and n_for_difference(a, b, 0.0) == np.inf


def test_the_powered_plan_raises_only_the_cells_of_undecided_claims_and_caps_them():
    from museum.analysis.claims import powered_plan

    frame = pd.concat([
        CASES["fig2_weight_gap"][UNDECIDED],  # learn cells of both teams: undecided
        waste(apf=normal(90, 2), selective_0_1=normal(14, 1), selective_0_5=normal(30, 1)),  # all decided
    ])  # fmt: skip
    frame["job"] = frame["team"] + "/" + frame["arm"]
    plan, short = powered_plan(frame, cap=400)
    assert set(plan) == {"homogeneous/learn", "heterogeneous/learn"}  # the decided arms are not rerun
    assert all(30 < n <= 400 for n in plan.values())
    assert any("homogeneous teams learn larger" in s for s in short)  # an effect of 0 needs more than any cap


def test_the_readme_block_is_replaced_and_nothing_else(tmp_path):
    from museum.analysis.report import README_END, README_START, update_readme

    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n{README_START}\nold table\n{README_END}\nafter\n")
    update_readme(readme, "| new | table |\n")
    assert readme.read_text() == f"# x\n\nbefore\n{README_START}\n| new | table |\n{README_END}\nafter\n"
    (tmp_path / "plain.md").write_text("no block\n")
    with pytest.raises(ValueError, match="claims:start"):
        update_readme(tmp_path / "plain.md", "| t |\n")
    assert (tmp_path / "plain.md").read_text() == "no block\n"


@pytest.mark.slow
def test_powered_runs_extend_the_jobs_of_undecided_claims_to_the_cap(tmp_path, capsys):
    from museum.pipelines.paper import powered_runs
    from tests.conftest import run_module

    out = tmp_path / "p"
    proc = run_module("museum.run", "-m", "mode=apf,learn", "episodes=5", "steps=1000", "progress=false",
                      f"hydra.sweep.dir={out / 'simplest'}", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert powered_runs(out, cap=9) == 0
    counts = {job.name: len(list((job / "episodes").glob("ep_*.mcap")))
              for job in (out / "simplest").iterdir() if job.is_dir()}  # fmt: skip
    assert counts["1_mode=learn"] == 9  # the tracker claims are undecided at 5: raised to the cap
    assert set(counts.values()) <= {5, 9}
    printed = capsys.readouterr().out
    assert "1_mode=learn to 9 episodes" in printed and "the cap may leave undecided" in printed
    assert "still undecided: " in printed  # at 9 episodes, said after the runs


PAPER_SOURCES = {
    # each threshold recomputed from what the paper says (docs/spec.md's inventory quotes it)
    "TRACK_ALL": 98 - 2,  # "around 98%"
    "TRACK_EFFECT": 2 / 2,  # half the 2-point band of "around 98%"
    "APF_WASTE_FACTOR": 2.0,  # "greatly shorten": at least halve
    "RATIO_SPREAD": 2.5 * 2.0,  # two and a half times WASTE_EFFECT
    "WASTE_EFFECT": 2.0,  # a tenth of the heuristics' 10-40% in Fig. 3, rounded
    "SLIGHTLY_BETTER": 2.0 / 2,
    "NONE_SHARE": 1 - 0.05 ** (1 / 30),  # 0 of 30 trials
    "SOME_SHARE": 1 - 0.5 ** (1 / 30),  # some of 30 trials, more often than not
    "EQUAL_CONTRAST": 3 / 30,  # 3 of the paper's 30 trials
    "FIXED_LEVEL": 1 - 3 / 30,  # 3 of 30 trials at another level
    "GAP_EFFECT": (3.0 - 0.1) / 10,  # a tenth of the widest weight difference
    "EVEN_MARGIN": 18 / 30 - 0.5,  # 60% is "more likely"
    "FASTER_TRACKER": 0.5 + (0.5 - 14 / 30),  # 46.7% is "almost the same chance"
    "TRACKED_ALL": 0.9 * 3,  # "almost all" of 3 targets
    "TRACKED_SIMILAR": 0.05 * 3,
    "BUSY_EFFECT": 0.5,  # half a robot
}


def test_every_threshold_is_pinned_to_its_source():
    import museum.analysis.claims as claims

    named = {
        n
        for n, v in vars(claims).items()
        if n.isupper() and isinstance(v, float) and n not in ("Z_POWER80", "ALPHA")
    }
    assert named == set(claims.THRESHOLD_SOURCES) == set(PAPER_SOURCES)  # each one has a source
    for name, value in PAPER_SOURCES.items():
        assert getattr(claims, name) == pytest.approx(value, rel=1e-12), name
    kinds = {kind for kind, _ in claims.THRESHOLD_SOURCES.values()}
    assert kinds <= {claims.PAPERS_NUMBER, claims.PAPERS_WORDS, claims.CONVENTION}
    for claim in CLAIMS:  # every claim names the threshold it is decided against
        assert claim.threshold.split(" = ")[0] in claims.THRESHOLD_SOURCES, claim.id


@pytest.mark.parametrize("bound", [0.0, 2.0, -1.0])
def test_each_decision_rule_at_its_bound(bound):
    from museum.analysis.claims import decide_at_least, decide_at_most, decide_within, every, some

    eps = 1e-9
    assert decide_at_least(bound, bound + 1, bound) == AGREES  # the bound itself is on the claim's side
    assert decide_at_least(bound - eps, bound + 1, bound) == UNDECIDED
    assert decide_at_least(bound - 1, bound - eps, bound) == DIFFERS
    assert decide_at_least(bound - 1, bound, bound) == UNDECIDED
    assert decide_at_most(bound - 1, bound, bound) == AGREES
    assert decide_at_most(bound - 1, bound + eps, bound) == UNDECIDED
    assert decide_at_most(bound + eps, bound + 1, bound) == DIFFERS
    assert decide_at_most(bound, bound + 1, bound) == UNDECIDED
    lo, hi = bound - 1, bound + 1
    assert decide_within(lo, hi, lo, hi) == AGREES
    assert (
        decide_within(lo - eps, hi, lo, hi) == UNDECIDED and decide_within(lo, hi + eps, lo, hi) == UNDECIDED
    )
    assert (
        decide_within(lo - 2, lo - eps, lo, hi) == DIFFERS
        and decide_within(hi + eps, hi + 2, lo, hi) == DIFFERS
    )
    for rule in (decide_at_least, decide_at_most):
        assert rule(float("nan"), float("nan"), bound) == UNDECIDED  # no interval: never decided
    assert every([AGREES, AGREES]) == AGREES and every([AGREES, UNDECIDED]) == UNDECIDED
    assert every([AGREES, UNDECIDED, DIFFERS]) == DIFFERS
    assert some([DIFFERS, AGREES]) == AGREES and some([DIFFERS, UNDECIDED]) == UNDECIDED
    assert some([DIFFERS, DIFFERS]) == DIFFERS


def test_a_claim_across_team_sizes_decides_on_every_size():
    agree = extended("busy_robots", 3, apf=normal(8, 0.3), all_0_8=normal(4, 0.3))
    close = extended("busy_robots", 6, apf=normal(4.2, 0.3), all_0_8=normal(4, 0.3))  # 0.2 above: under 0.5
    assert result_of("fig5_apf_busiest", agree).verdict == AGREES
    both = result_of("fig5_apf_busiest", pd.concat([agree, close]))
    assert both.verdict == DIFFERS and "6 robots" in both.detail and "3 robots" in both.detail
    # 'sometimes worse': one team size where learning is worse is enough
    worse = extended("busy_robots", 3, selective_0_5=normal(4, 0.1), learn=normal(5, 0.1))
    same = extended("busy_robots", 6, selective_0_5=normal(4, 0.1, seed=1), learn=normal(4, 0.1, seed=2))
    assert result_of("learning_worse_than_selective_extended", pd.concat([worse, same])).verdict == AGREES
    assert result_of("learning_worse_than_selective_extended", same).verdict == DIFFERS


def test_the_powered_plan_raises_only_the_undecided_team_sizes_and_arms():
    from museum.analysis.claims import powered_plan

    decided = extended("tracked_targets", 6, apf=normal(2.95, 0.02), learn=normal(2.95, 0.02))
    open_size = extended("tracked_targets", 3, apf=normal(2.95, 0.02), learn=normal(2.7, 0.1))
    frame = pd.concat([decided, open_size])
    frame["job"] = frame["n_robots"].astype(str) + "/" + frame["arm"]
    plan, _ = powered_plan(frame, cap=400)
    assert set(plan) == {"3/learn"}  # fig4_tracked is open only for learning at 3 robots


def test_a_pooled_claim_asks_each_team_for_its_share_of_the_trials():
    one = result_of(
        "fig2_no_coordination_some_equal",
        learners("homogeneous", False, weight_diff_level=2 * (1 - flags(1, 30))),
    )
    two = result_of(
        "fig2_no_coordination_some_equal",
        pd.concat(
            [
                learners(t, False, weight_diff_level=2 * (1 - flags(k, 15)))
                for t, k in (("homogeneous", 1), ("heterogeneous", 0))
            ]
        ),
    )
    assert one.verdict == two.verdict == UNDECIDED
    assert two.n_needed == np.ceil(one.n_needed / 2)


def test_the_powered_protocol_looks_at_sizes_fixed_in_advance_each_at_the_corrected_level():
    from museum.analysis.claims import look_level, look_sizes, powered_plan

    assert look_sizes(30, 800) == (30, 60, 120, 240, 480, 800) and look_sizes(30, 30) == (30,)
    assert look_sizes(10, 100) == (10, 20, 40, 80, 100)
    assert look_level(1) == 0.95 and look_level(4) == pytest.approx(1 - 0.05 / 4)
    # 218 of 400: robot 0's share's 95% interval lies within 50 +- 10 (49.6-59.3%), its 98.75% one does not
    frame = learners("homogeneous", tracker=1 - flags(218, 400))
    once, four = (
        result_of("tracker_homogeneous", frame),
        dict((c.id, r) for c, r in evaluate_claims(frame, looks=4))["tracker_homogeneous"],
    )
    assert once.verdict == AGREES and four.verdict == UNDECIDED
    frame["job"] = "hom/learn"
    plan, _ = powered_plan(frame, cap=800, sizes=(30, 90, 270, 800))  # any sizes fixed in advance
    assert plan == {"hom/learn": 800}  # raised to the next look of the protocol above its 400 episodes


def test_an_extension_writes_event_logs_and_keeps_every_override_that_fixes_the_episodes(
    tmp_path, monkeypatch
):
    import museum.pipelines.paper as paper

    job = tmp_path / "job"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text("- mode=learn\n- record=mcap\n- record.block_steps=100\n")
    ran = []
    monkeypatch.setattr(paper, "_run", lambda cmd: ran.append(cmd) or 0)
    assert paper.extend_job(job, 60) == 0
    args = ran[0][3:]
    assert "record=mcap" not in args and "record=events" in args  # the log's form, not its results
    assert "record.block_steps=100" in args and "mode=learn" in args and "episodes=60" in args
