"""The report from stored logs: metrics recomputed exactly, figures and problems listed."""

import numpy as np
import pandas as pd
import pytest

from museum.analysis.load import load_rows
from museum.analysis.report import build_report
from museum.jobs.job import run_job
from museum.logs.writer import write_episode
from museum.model.episode import run_episode
from tests.conftest import run_module

FIGURES = ("fig2_weight_difference", "fig3_waste", "fig4_tracked_targets", "fig5_busy_robots", "fig4_large_tracked",
           "fig5_large_busy", "fig6_learning_curves", "fig7_freeze_timing", "fig8_sensitivity")  # fmt: skip


def test_rows_hold_the_metrics_of_the_state_and_problems_are_listed(tmp_path, small_cfg):
    """A row is read from the light channels alone; its metrics (from the summary) are the ones the
    full-rate observation masks give when recomputed."""
    from museum.logs.reader import read_episode
    from museum.model.metrics import METRIC_NAMES, episode_metrics

    cfg = small_cfg("learn", steps=800)
    job = tmp_path / "job"
    rows = run_job(cfg, job)
    (job / "episodes" / "ep_009.mcap").write_bytes((job / "episodes" / "ep_000.mcap").read_bytes()[:5000])
    df, problems = load_rows([tmp_path])
    assert len(df) == 2 and len(problems) == 1 and "ep_009.mcap" in problems[0]
    assert df["waste_pct"].tolist() == pytest.approx([r["waste_pct"] for r in rows])
    for row in df.to_dict("records"):
        recomputed = episode_metrics(read_episode(row["path"]).observed, cfg.scenario.n_targets)
        assert {k: row[k] for k in METRIC_NAMES} == pytest.approx(recomputed, rel=1e-12)
    again, _ = load_rows([tmp_path])  # from the cache
    assert again["waste_pct"].tolist() == df["waste_pct"].tolist()
    assert again["row_digest"].tolist() == df["row_digest"].tolist() and df["row_digest"].nunique() == 2


def test_a_summary_without_its_metrics_is_a_problem(tmp_path, small_cfg):
    from museum.model.episode import episode_row

    cfg = small_cfg("apf", steps=200)
    result = run_episode(cfg, 0, record=True)
    row = {k: v for k, v in episode_row(cfg, result).items() if k != "busy_robots"}
    write_episode(tmp_path / "job" / "episodes" / "ep_000.mcap", cfg, result, row=row)
    df, problems = load_rows([tmp_path])
    assert df.empty and len(problems) == 1 and "lacks the metrics busy_robots" in problems[0]


def test_report_holds_figures_and_escapes(tmp_path, small_cfg):
    for mode in ("apf", "selective", "learn"):
        cfg = small_cfg(mode, steps=600)
        cfg.team.name = "<b>hom</b>" if mode == "apf" else "homogeneous"
        write_episode(
            tmp_path / "logs" / mode / "episodes" / "ep_000.mcap", cfg, run_episode(cfg, 0, record=True)
        )
    (tmp_path / "logs" / "junk.mcap").write_text("junk")
    n = build_report([tmp_path / "logs"], tmp_path / "out")
    assert n == 3
    page = (tmp_path / "out" / "report.html").read_text()
    figures = sorted(p.name for p in (tmp_path / "out").glob("fig*.png"))
    assert figures == [
        "fig2_weight_difference.png",
        "fig3_waste.png",
        "fig6_learning_curves.png",
        "fig7_freeze_timing.png",
    ]
    assert page.count("data:image/png;base64,") == len(figures)  # no extended data, no sensitivity sweep
    assert sorted(p.name for p in (tmp_path / "out").glob("fig*.svg")) == [
        f.replace(".png", ".svg") for f in figures
    ]
    from PIL import Image

    from museum.analysis.figures import PAGE_WIDTH

    for name in figures:  # each fits the page (Fig. 6 draws a panel per team and coordination)
        with Image.open(tmp_path / "out" / name) as image:
            assert image.size[0] <= 110 * PAGE_WIDTH, name
    assert "&lt;b&gt;hom&lt;/b&gt;" in page and "<b>hom</b>" not in page
    assert "junk.mcap" in page
    assert "Fig. 4" in (tmp_path / "out" / "report.md").read_text().split("## Missing")[1]


def test_rows_of_a_copied_job_name_the_copy_as_rows_read_afresh_do(tmp_path, small_cfg):
    """A job copied with its row cache and file times (``cp -a``, ``rsync -a``, ``shutil.copytree``): the
    cached rows of the copy are the rows its logs give read afresh -- its own paths and job, and a digest
    of those -- not the original's, which would pool or label the copy as the original."""
    import os
    import shutil

    from museum.analysis.load import CACHE

    run_job(small_cfg("apf", steps=300), tmp_path / "a" / "job")
    original, _ = load_rows([tmp_path / "a"])  # writes the row cache beside the logs
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    cache = tmp_path / "b" / "job" / "episodes" / CACHE
    assert cache.is_file()
    cached, _ = load_rows([tmp_path / "b"])
    cache.unlink()
    afresh, _ = load_rows([tmp_path / "b"])
    pd.testing.assert_frame_equal(cached, afresh)
    assert set(afresh["job"]) == {os.path.realpath(tmp_path / "b" / "job")}
    assert set(afresh["row_digest"]).isdisjoint(original["row_digest"])
    again, _ = load_rows([tmp_path / "b"])  # and the copy's own cache, written by now, gives them too
    pd.testing.assert_frame_equal(again, afresh)


def test_learning_history_from_the_log(tmp_path, small_cfg):
    cfg = small_cfg("learn", steps=4000)
    result = run_episode(cfg, 0, record=True)
    path = tmp_path / "job" / "episodes" / "ep_000.mcap"
    write_episode(path, cfg, result)
    from museum.analysis.load import CURVE_BINS, row_from_log

    row = row_from_log(path)
    from museum.model.states import state_index

    s11 = state_index(1, 1, cfg.learn.max_targets_state, cfg.learn.max_robots_state)
    for i in (0, 1):
        assert row[f"freeze11_r{i}"] == result.freeze_step[i, s11]
        weights = result.trace.weight[:, i].reshape(CURVE_BINS, -1).mean(axis=1)
        assert row[f"curve_weight_r{i}"] == pytest.approx(weights.tolist())
        dec = result.trace.decisions
        mine = dec[(dec[:, 1] == i) & (dec[:, 3] == s11)]
        for b, edge in enumerate(np.linspace(0, 4000, CURVE_BINS + 1)[1:].astype(int)):
            before = mine[mine[:, 0] < edge]
            expected = before[-1, -3:].tolist() if len(before) else [10.0] * 3
            assert row[f"curve_q11_r{i}"][b] == expected


def test_sensitivity_uses_each_parameter_alone():
    from museum.analysis.figures import fig_sensitivity, sensitivity_rows

    rows = []
    for tag, radius, alpha in (("base", 1.0, 0.1), ("sense_radius", 0.8, 0.1), ("alpha", 1.0, 0.2)):
        rows.append(
            {
                "tag": tag,
                "sense_radius": radius,
                "alpha": alpha,
                "arm": "learn",
                "mode": "learn",
                "waste_pct": 10.0 * radius + alpha,
                "weight_diff_level": 1,
            }
        )
    df = pd.DataFrame(rows)
    assert sorted(sensitivity_rows(df, "alpha")["tag"]) == ["alpha", "base"]
    fig = fig_sensitivity(df)
    assert [ax.get_title() for ax in fig.axes[:2]] == ["sense_radius", "alpha"]  # the top row
    line = fig.axes[0].get_lines()[0]
    assert line.get_xdata().tolist() == [0.8, 1.0] and line.get_ydata().tolist() == pytest.approx([8.1, 10.1])


def test_nothing_readable_exits_nonzero(tmp_path):
    (tmp_path / "a.mcap").write_text("nope")
    proc = run_module("museum.analysis.report", tmp_path, "--out", tmp_path / "o")
    assert (
        proc.returncode == 1 and "no readable episode log" in proc.stderr and "Traceback" not in proc.stderr
    )


def test_first_freeze_table_counts_by_hand():
    from museum.analysis.report import first_freeze_table

    rows = [  # (freeze r0, freeze r1, action r0, action r1)
        (100, 500, 0, 2),  # r0 first, froze small, other large
        (900, 300, 2, 0),  # r1 first, froze small, other large
        (200, -1, 0, 0),  # r0 first (r1 never), froze small, other small
        (-1, -1, 1, 1),  # nobody froze
    ]
    df = pd.DataFrame(
        [
            {
                "team": "homogeneous",
                "coordination": True,
                "n_robots": 2,
                "freeze11_r0": a,
                "freeze11_r1": b,
                "action11_r0": c,
                "action11_r1": d,
            }
            for a, b, c, d in rows
        ]  # fmt: skip
    )
    t = first_freeze_table(df).iloc[0]
    assert (t["episodes"], t["someone froze"], t["first froze small"], t["first froze large"]) == (4, 3, 3, 0)
    assert t["... other ends small"] == 1 and t["robot 0 first %"] == pytest.approx(66.7, abs=0.5)


def test_markdown_escapes_markup_from_logs():
    from museum.analysis.report import md_escape

    assert md_escape("<script>x</script>|[a](b)") == "&lt;script&gt;x&lt;/script&gt;\\|\\[a\\](b)"
    assert md_escape("tag\n# heading\r\n- bullet") == "tag # heading - bullet"


def test_an_arm_of_two_configurations_is_not_pooled():
    import json

    import pandas as pd

    from museum.analysis.report import CELL_KEYS, split_mixed

    def rows(arm, config_id, alpha, n):
        ident = json.dumps({"learn.alpha": alpha})
        return [dict(scenario="simplest", team="homogeneous", n_robots=2, n_targets=1, arm=arm, tag="",
                     config_id=config_id, identity=ident)] * n  # fmt: skip

    frame = pd.DataFrame(rows("learn", "a", 0.3, 3) + rows("learn", "b", 0.9, 2) + rows("apf", "c", 0.3, 4))
    kept, problems = split_mixed(frame, CELL_KEYS)
    assert list(kept["arm"]) == ["apf"] * 4
    assert len(problems) == 1 and "5 episodes of 2 configurations" in problems[0]
    assert "learn.alpha 0.3 -> 0.9" in problems[0]


def test_every_config_field_is_a_column_so_a_new_sweep_axis_needs_no_code(tmp_path, small_cfg):
    """A parameter no analysis code names (behaviour.wall_gain) swept in two jobs: the episode table has it
    as a column, the report's sensitivity axes include it, and the two jobs are not pooled."""
    from museum.analysis.figures import varying_parameters
    from museum.analysis.report import PAIR_KEYS
    from museum.config import config_columns, identity

    for gain in (1.0, 2.5):
        cfg = small_cfg("apf", steps=200)
        cfg.behaviour.wall_gain = gain
        run_job(cfg, tmp_path / f"gain{gain}")
    frame, problems = load_rows([tmp_path])
    assert not problems
    assert sorted(frame["wall_gain"].unique()) == [1.0, 2.5]
    assert "wall_gain" in varying_parameters(frame)
    assert "wall_gain" in PAIR_KEYS  # a world parameter: episodes of different gains never pair
    assert set(config_columns(identity(cfg))) <= set(frame.columns)


def test_the_report_groups_by_target_motion_model(tmp_path, small_cfg):
    from museum.config import TargetsConfig

    for motion in ("random_walk", "straight", "waypoints"):
        for mode in ("apf", "learn"):
            cfg = small_cfg(mode, steps=300)
            cfg.targets = TargetsConfig(motion=motion)
            run_job(cfg, tmp_path / f"{motion}-{mode}")
    out = tmp_path / "report"
    assert build_report([tmp_path], out) == 3 * 2 * 2
    md = (out / "report.md").read_text()
    section = md.split("## Beyond the paper: target motion models (untagged runs)")[1].split("## ")[0]
    for motion in ("random_walk", "straight", "waypoints"):
        assert section.count(f"| {motion} ") == 2, motion  # one row per arm
    per_arm = md.split("## Per arm")[1].split("## ")[0]
    assert "n=2," in per_arm and "n=6," not in per_arm  # the paper's tables: random_walk episodes only


def test_every_file_the_report_writes_is_recorded_as_museums(tmp_path, small_cfg):
    """pipelines.paper --fresh deletes only what museum recorded writing: an unrecorded report file would
    block it."""
    from museum.files.written import BOOKKEEPING, recorded

    run_job(small_cfg("learn", steps=300), tmp_path / "job")
    assert build_report([tmp_path / "job"], tmp_path / "out") == 2
    written = {p.name for p in (tmp_path / "out").iterdir()} - set(BOOKKEEPING)
    assert {"claims.md", "report.html", "episodes.csv"} <= written
    assert written <= recorded(tmp_path / "out")


def test_the_report_names_the_model_each_verdict_comes_from(tmp_path, small_cfg):
    """Runs of the calibrated model say so; runs with a mechanism on say which preset and what differs; runs
    of two models name each with its cells (literal's learner beside a calibrated apf)."""
    from museum.analysis.models import label, models_line, presets
    from museum.config import LearnConfig, compose

    assert label(presets()["literal"]) == "literal" and label(presets()["calibrated"]) == "calibrated"
    for name, learn in (("plain", LearnConfig()), ("timed", LearnConfig(reselect_speed_exponent=1.0))):
        cfg = small_cfg("learn", steps=200)
        cfg.learn = learn
        run_job(cfg, tmp_path / name / "learn")
        run_job(small_cfg("apf", steps=200), tmp_path / name / "apf")
    for name, expected in (("plain", "Model: calibrated."),
                           ("timed", "Models: calibrated for simplest homogeneous apf; calibrated with "
                                     "reselect_speed_exponent=1.0 for simplest homogeneous learn.")):  # fmt: skip
        build_report([tmp_path / name], tmp_path / f"report-{name}")
        assert expected in (tmp_path / f"report-{name}" / "claims.md").read_text()
    literal = compose(["model=literal", "mode=learn", "steps=200", "episodes=1"])
    run_job(literal, tmp_path / "literal")
    frame, _ = load_rows([tmp_path / "literal"])
    frame["arm"] = "learn"
    assert models_line(frame) == "Model: literal."


def test_timings_name_every_stage_of_the_report(tmp_path, small_cfg):
    import re

    run_job(small_cfg("apf", steps=200), tmp_path / "apf")
    r = run_module("museum.analysis.report", tmp_path / "apf", "--out", tmp_path / "out", "--timings")
    assert r.returncode == 0, r.stderr
    line = r.stdout.strip().splitlines()[-1]
    stages = re.findall(r"([a-zA-Z ]+) (\d+\.\d\d) s", line.split(": ", 1)[1].split(";")[0])
    assert [name.strip(", ") for name, _ in stages] == ["read logs", "episode table", "cells", "claims", "tables",
                                                        "figures", "report files"]  # fmt: skip
    total = float(line.rsplit("total ", 1)[1].split(" s")[0])
    # the total is the stages' sum, and each of the 8 printed figures is rounded to 0.01 s: off by 0.04 at most
    assert abs(sum(float(s) for _, s in stages) - total) <= 0.005 * (len(stages) + 1) + 1e-9
    assert line.endswith("; 9 of 9 figures drawn")  # a small report draws here, not in worker processes
    again = run_module("museum.analysis.report", tmp_path / "apf", "--out", tmp_path / "out", "--timings")
    assert (
        again.stdout.strip()
        .splitlines()[-1]
        .endswith("; 0 of 9 figures drawn; from the cache: " + ", ".join([*FIGURES, "claims", "tables"]))
    )
    assert (
        "timings:"
        not in run_module("museum.analysis.report", tmp_path / "apf", "--out", tmp_path / "o2").stdout
    )


def _outputs(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if not p.name.startswith(".")}


def test_a_cached_report_equals_a_cold_one_byte_for_byte(tmp_path, small_cfg, monkeypatch):
    """Every stage result the report reuses gives the files a report built from scratch gives: after no
    change, after a log changed, after a PNG was overwritten, with a corrupt cache file, and a change of
    the code empties the cache. A report whose every stage is cached starts no worker process."""
    import museum.analysis.stage_cache as stage_cache
    import museum.jobs.pools
    from museum.analysis.report import Stages

    logs = tmp_path / "logs"
    for mode in ("apf", "learn"):
        cfg = small_cfg(mode, steps=600)
        for k in range(2):
            write_episode(logs / mode / "episodes" / f"ep_00{k}.mcap", cfg, run_episode(cfg, k, record=True))

    def report(out):
        stages = Stages()
        assert build_report([logs], out, stages) == 4
        return _outputs(out), stages.notes[-1]

    out = tmp_path / "out"
    cold, note = report(out)
    assert note == "9 of 9 figures drawn" and {"report.md", "report.html", "fig3_waste.png"} <= set(cold)

    def no_pool(*args, **kwargs):
        raise AssertionError("a cached report started worker processes")

    monkeypatch.setattr(museum.jobs.pools, "process_pool", no_pool)
    again, note = report(out)
    assert again == cold and note.startswith("0 of 9 figures drawn; from the cache: fig2_weight_difference")
    monkeypatch.undo()

    cfg = small_cfg("learn", steps=600)  # another episode in the place of learn's ep_001
    write_episode(logs / "learn" / "episodes" / "ep_001.mcap", cfg, run_episode(cfg, 7, record=True))
    changed, note = report(out)
    fresh, _ = report(tmp_path / "fresh")
    assert changed == fresh != cold and "claims" not in note  # Fig. 3's and the claims' rows changed

    (out / "fig3_waste.png").write_bytes(b"not the figure")
    assert report(out)[0] == fresh
    (out / stage_cache.CACHE_FILE).write_text("[not json")
    assert report(out)[0] == fresh

    monkeypatch.setattr(stage_cache, "code_digest", lambda: "another version of the code")
    other, note = report(out)
    assert other == fresh and note == "9 of 9 figures drawn"


def test_paired_differences_pair_episodes_of_the_same_world_by_hand():
    """learn minus apf on the seeds both ran; a world field missing in both still pairs (equal missing
    values), one that differs does not; the t-test is scipy's on those pairs."""
    from scipy import stats

    from museum.analysis.report import tables

    waste = {"learn": {0: 10.0, 1: 20.0, 2: 30.0, 3: 40.0, 4: 50.0, 5: 99.0, 6: 70.0},
             "apf": {0: 5.0, 1: 5.0, 2: 5.0, 3: 5.0, 4: 60.0, 6: 1.0}}  # fmt: skip
    rows = []
    for a, values in waste.items():
        for seed, w in values.items():
            rows.append({"scenario": "simplest", "team": "homogeneous", "n_robots": 2, "arm": a, "mode": a,
                         "tracker": np.nan, "track_pct": 50.0, "waste_pct": w, "busy_robots": 1.0,
                         "seed": str(seed), "steps": 100, "episode": seed, "sense_radius": np.nan,
                         "arena": 7.0 if (a, seed) == ("learn", 6) else 6.0})  # fmt: skip
    out = dict(tables(pd.DataFrame(rows)))
    paired = out["Paired waste differences, learn vs each arm, same episodes (seeds)"].iloc[0]
    d = np.array([5.0, 15.0, 25.0, 35.0, -10.0])
    assert paired["learn minus"] == "apf" and paired["pairs"] == 5
    assert paired["waste diff (points)"].startswith(f"{d.mean():.1f} [")
    p = stats.ttest_rel([10.0, 20, 30, 40, 50], [5.0, 5, 5, 5, 60]).pvalue
    assert paired["paired t-test p"] == f"{p:.3g}"


def test_preparing_a_report_on_the_finished_logs_caches_their_rows_and_changes_nothing(tmp_path, small_cfg):
    import json

    from museum.analysis.load import CACHE
    from museum.analysis.report import prepare

    for mode in ("apf", "learn"):
        cfg = small_cfg(mode, steps=400)
        write_episode(tmp_path / mode / "episodes" / "ep_000.mcap", cfg, run_episode(cfg, 0, record=True))
    prepare([tmp_path / "apf"])
    assert set(json.loads((tmp_path / "apf" / "episodes" / CACHE).read_text())) == {"ep_000.mcap"}
    assert not (tmp_path / "learn" / "episodes" / CACHE).exists()
    build_report([tmp_path / "apf", tmp_path / "learn"], tmp_path / "prepared")
    for p in tmp_path.rglob(CACHE):
        p.unlink()
    build_report([tmp_path / "apf", tmp_path / "learn"], tmp_path / "plain")
    assert _outputs(tmp_path / "prepared") == _outputs(tmp_path / "plain")


def test_the_os_is_asked_to_read_ahead_each_logs_head_and_tail_by_hand(tmp_path, monkeypatch):
    import os

    import museum.analysis.load as load

    small, big = tmp_path / "small.mcap", tmp_path / "big.mcap"
    small.write_bytes(b"x" * 1000)
    big.write_bytes(b"x" * (200 * 1024))
    asked = []
    monkeypatch.setattr(
        os, "posix_fadvise", lambda fd, offset, length, advice: asked.append((offset, length))
    )
    load.ask_to_read_ahead([small, tmp_path / "gone.mcap", big])  # a missing log is the worker's to report
    head, tail = load.READ_AHEAD_HEAD, load.READ_AHEAD_TAIL
    assert asked == [(0, 1000), (0, 1000), (0, head), (200 * 1024 - tail, tail)]


def test_an_episode_shorter_than_the_learning_curve_bins_reads_without_numpy_warnings(tmp_path, small_cfg):
    """5 steps in 20 bins: the empty bins are NaN (no data), not a 'Mean of empty slice' on the user's
    screen; the others are the mean weight of their steps."""
    import warnings

    from museum.analysis.load import CURVE_BINS

    run_job(small_cfg("learn", steps=5), tmp_path / "job")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        df, problems = load_rows([tmp_path])
    assert not problems and len(df) == 2
    edges = np.linspace(0, 5, CURVE_BINS + 1).astype(int)
    empty = edges[:-1] == edges[1:]
    for curve in df["curve_weight_r0"]:
        curve = np.array(curve)
        assert len(curve) == CURVE_BINS and empty.sum() == 15
        assert np.isnan(curve[empty]).all() and np.isfinite(curve[~empty]).all()


def test_the_claims_say_which_cells_they_judged_and_what_they_left_out_by_hand():
    from museum.analysis.report import judged_line, paper_frame

    def rows(arm, config_id, n, motion="random_walk", tag=""):
        return [dict(scenario="simplest", team="homogeneous", n_robots=2, n_targets=1, arm=arm, tag=tag,
                     target_motion=motion, config_id=config_id, identity='{"a": 1}', code="c")] * n  # fmt: skip

    df = pd.DataFrame(rows("apf", "a", 3) + rows("all 0.8", "b", 2) + rows("learn", "c", 2) + rows("learn", "d", 1)
                      + rows("apf", "e", 4, motion="evasive"))  # fmt: skip
    paper, _ = paper_frame(df)
    line = judged_line(df, paper)
    assert "judged on 5 episodes in 2 cells" in line
    assert "4 of other target motion models" in line and "3 in cells that mix configurations" in line
