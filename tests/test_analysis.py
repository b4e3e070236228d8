"""The report from stored logs: metrics recomputed exactly, figures and problems listed."""

import subprocess
import sys

import pandas as pd
import pytest

from analysis.figures import arm
from analysis.load import load_rows
from analysis.report import build_report, claims
from museum.episode import run_episode
from museum.job import run_job
from museum.logs.writer import write_episode


def test_rows_recompute_metrics_and_problems_are_listed(tmp_path, small_cfg):
    cfg = small_cfg("learn", steps=800)
    job = tmp_path / "job"
    rows = run_job(cfg, job)
    (job / "episodes" / "ep_009.mcap").write_bytes((job / "episodes" / "ep_000.mcap").read_bytes()[:5000])
    df, problems = load_rows([tmp_path])
    assert len(df) == 2 and len(problems) == 1 and "ep_009.mcap" in problems[0]
    assert df["waste_pct"].tolist() == pytest.approx([r["waste_pct"] for r in rows])
    again, _ = load_rows([tmp_path])  # from the cache
    assert again["waste_pct"].tolist() == df["waste_pct"].tolist()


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
    assert page.count("data:image/png;base64,") == 2  # Fig. 2 and Fig. 3; no extended data
    assert "&lt;b&gt;hom&lt;/b&gt;" in page and "<b>hom</b>" not in page
    assert "junk.mcap" in page
    assert "Fig. 4" in (tmp_path / "out" / "report.md").read_text().split("## Missing")[1]


def test_claim_verdicts_on_a_known_table():
    df = pd.DataFrame(
        [
            {
                "scenario": "simplest",
                "team": "homogeneous",
                "mode": m,
                "ratio": r,
                "coordination": c,
                "track_pct": 98.0,
                "waste_pct": w,
                "weight_diff_level": lv,
                "tracker": 0,
                "episode": 0,
            }
            for m, r, c, w, lv in [
                ("apf", None, None, 90.0, None),
                ("all", 0.8, None, 30.0, None),
                ("selective", 0.1, None, 10.0, None),
                ("learn", None, True, 20.0, 2),
            ]
        ]
    )
    df["arm"] = df.apply(arm, axis=1)
    verdicts = {c: v for c, _, v in claims(df)}
    assert verdicts["Fig. 3 (homogeneous): pure APF waste is high, heuristics much lower"] == "agrees"
    assert verdicts["Fig. 3 (homogeneous): learning is as good as the heuristics"] == "agrees"
    assert verdicts["Fig. 2: with coordination, none equal-weight pairs in (1,1)"] == "agrees"


def test_nothing_readable_exits_nonzero(tmp_path):
    (tmp_path / "a.mcap").write_text("nope")
    proc = subprocess.run(
        [sys.executable, "-m", "analysis.report", str(tmp_path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
    )
    assert (
        proc.returncode == 1 and "no readable episode log" in proc.stderr and "Traceback" not in proc.stderr
    )
