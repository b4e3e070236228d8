"""The report's opening and its figures: the abstract computed from the verdicts, Fig. 2's contrast panel,
Fig. 8 only with its experiment and its legend outside the data, every figure within the page and
written as SVG too, the same bytes each time."""

import numpy as np
import pandas as pd
import pytest

from tests.analysis.test_claim_verdicts import CASES, equal_pairs, learners, normal, waste

AGREES, DIFFERS, UNDECIDED = "agrees", "differs", "undecided"


def test_the_abstract_counts_the_verdicts_and_gives_each_difference_its_numbers_and_mechanism():
    from museum.analysis.claims import evaluate_claims
    from museum.analysis.report import abstract, abstract_html

    frame = pd.concat([
        CASES["fig3_apf_homogeneous"][AGREES],  # decides the Fig. 3 claims of the homogeneous team
        CASES["tracker_heterogeneous"][DIFFERS],
    ])  # fmt: skip
    results = evaluate_claims(frame)
    verdicts = [r.verdict for _, r in results if r is not None]
    lines = abstract(results)
    counts = f"**{verdicts.count(AGREES)} reproduce, {verdicts.count(DIFFERS)} differ, {verdicts.count(UNDECIDED)} are undecided**"
    assert counts in lines[0] and f"Of the paper's {len(results)} claims, {len(verdicts)} have" in lines[0]
    differ = [line for line in lines if "heterogeneous: the faster robot" in line]
    assert len(differ) == 1 and "Ours: 20% (12 of 60)" in differ[0] and "(paper: 60%)" in differ[0]
    number = differ[0].split(")")[0] + ")"  # '- (k)': the mechanism study's answer names it by k
    assert any(
        line.startswith(number) and "two robots that both stay" in line
        for line in lines[lines.index(differ[0]) + 1 :]
    )
    assert any(line.startswith("Reproduced: ") and "pure APF is unacceptable" in line for line in lines)
    page = abstract_html(lines)
    assert page.count("<li>") == sum(line.startswith("- ") for line in lines) and "<strong>" in page
    assert abstract([(c, None) for c, _ in results]) == []  # no claim with data: no abstract


def test_fig2_draws_the_contrast_of_the_two_learners_with_its_interval():
    from museum.analysis.claims import EQUAL_CONTRAST
    from museum.analysis.figures import fig_weight_difference
    from museum.analysis.stats import share_difference_interval

    frame = equal_pairs((6, 20), (0, 20))  # homogeneous: 30% equal without, none with
    fig = fig_weight_difference(frame)
    assert [ax.get_title() for ax in fig.axes] == [
        "without coordination",
        "with coordination",
        "without minus with",
    ]
    contrast = fig.axes[2]
    heights = [bar.get_height() for bar in contrast.patches]
    assert heights == pytest.approx([30.0, 0.0, -30.0])  # level 0 gains what level 2 loses
    gap, lo, hi = share_difference_interval(np.arange(20) < 6, np.zeros(20, bool))
    segments = contrast.collections[0].get_segments()  # the error bars
    assert segments[0][:, 1] == pytest.approx([100 * lo, 100 * hi])
    assert any(line.get_ydata()[0] == pytest.approx(100 * EQUAL_CONTRAST) for line in contrast.get_lines())
    one = fig_weight_difference(learners("homogeneous", weight_diff_level=np.full(20, 2)))
    assert len(one.axes) == 2  # one learner: no contrast to draw


def _sensitivity_rows(tagged: bool) -> pd.DataFrame:
    rows = []
    for tag, alpha, arm in [("base", 0.1, "learn"), ("alpha", 0.2, "learn"), ("base", 0.1, "selective 0.5"),
                            ("alpha", 0.2, "selective 0.5")]:  # fmt: skip
        rows.append({"tag": tag if tagged else "", "alpha": alpha, "arm": arm, "mode": arm.split()[0],
                     "waste_pct": 10 + 10 * alpha, "weight_diff_level": 1})  # fmt: skip
    return pd.DataFrame(rows)


def test_fig8_appears_only_when_its_experiment_ran_with_its_legend_outside_the_data():
    from museum.analysis.figures import PAGE_WIDTH, fig_sensitivity

    assert fig_sensitivity(_sensitivity_rows(tagged=False)) is None  # a parameter varied by hand: no Fig. 8
    fig = fig_sensitivity(_sensitivity_rows(tagged=True))
    assert all(ax.get_legend() is None for ax in fig.axes) and len(fig.legends) == 1
    assert sorted(t.get_text() for t in fig.legends[0].get_texts()) == ["learn", "selective 0.5"]
    assert fig.get_size_inches()[0] <= PAGE_WIDTH


def test_a_figure_is_the_same_png_and_svg_each_time():
    from museum.analysis.figures import draw_figure, fig_waste, fig_weight_difference

    frame = pd.concat([equal_pairs((6, 20), (0, 20)), waste(apf=normal(90, 2), selective_0_1=normal(10, 2))])
    for draw in (fig_weight_difference, fig_waste):
        png, svg = draw_figure(draw, (frame,))
        assert png.startswith(b"\x89PNG") and b"<svg" in svg
        assert draw_figure(draw, (frame,)) == (png, svg)  # no date, no random ids


def test_a_claim_of_several_team_sizes_is_summed_up_by_the_size_that_decides_it():
    from museum.analysis.claims import evaluate_claims
    from museum.analysis.report import abstract
    from tests.analysis.test_claim_verdicts import extended

    agree = extended("busy_robots", 3, apf=normal(8, 0.3), all_0_8=normal(4, 0.3))
    close = extended("busy_robots", 6, apf=normal(4.2, 0.3), all_0_8=normal(4, 0.3))  # 0.2 above: differs
    lines = abstract(evaluate_claims(pd.concat([agree, close])))
    line = next(line for line in lines if "pure APF requires more robots" in line)
    assert "Ours: 6 robots: APF 4.20" in line and "3 robots" not in line


@pytest.mark.parametrize("coordination", [True, False])
def test_fig2_of_one_learner_alone_draws_its_panel_and_the_others_empty(coordination):
    from museum.analysis.figures import fig_weight_difference

    fig = fig_weight_difference(learners("homogeneous", coordination, weight_diff_level=np.full(20, 2)))
    drawn = [len(ax.patches) for ax in fig.axes]
    assert drawn == ([0, 3] if coordination else [3, 0]) and len(fig.legends) == 1
