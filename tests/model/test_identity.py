"""An episode's identity -- its configuration, the code that ran it, its seed and index -- and what uses it:
resume, the report and the catalog count each identity once and never pool other code unasked."""

import re

import pytest

from museum.logs.reader import read_events, read_summary
from museum.model import provenance


def test_the_code_digest_follows_the_code_not_its_docstrings_comments_or_layout():
    base = 'X = 1\n"""what X is"""\n\n\ndef f(a):\n    """doc"""\n    return a + X  # why\n'
    same = "X = 1\n\ndef f(a):\n    return (a +\n            X)\n"
    other = 'X = 2\n"""what X is"""\n\n\ndef f(a):\n    """doc"""\n    return a + X\n'
    assert provenance.source_digest(base) == provenance.source_digest(same)
    assert provenance.source_digest(base) != provenance.source_digest(other)
    assert provenance.source_digest("def f(a):\n    return a + 1\n") != provenance.source_digest(
        "def f(a):\n    return a - 1\n"
    )


def test_every_result_source_is_a_module_of_the_model():
    from pathlib import Path

    package = Path(provenance.__file__).parents[1]
    assert all((package / name).is_file() for name in provenance.RESULT_SOURCES)
    assert {"model/kernel.py", "model/episode.py", "model/metrics.py"} <= set(provenance.RESULT_SOURCES)


def with_code(monkeypatch, digest: str) -> str:
    """Make this process's code version ``<version>+<digest>``, as if the model's sources had changed."""
    monkeypatch.setattr(provenance, "code_digest", lambda: digest)
    return provenance.code_version()


def test_a_log_records_the_code_that_made_it(tmp_path, small_cfg, monkeypatch):
    from museum.jobs.job import episode_path, run_job

    code = with_code(monkeypatch, "aaaaaaaaaaaa")
    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path)
    log = read_events(episode_path(tmp_path, 0))
    assert log.summary["code"] == code and log.summary["row"]["code"] == code
    assert log.episode_meta["code"] == code
    assert "code" in (tmp_path / "summary.csv").read_text().splitlines()[0].split(",")


def test_resume_refuses_episodes_of_other_code_naming_both_and_redoes_them_only_when_asked(
    tmp_path, small_cfg, monkeypatch
):
    from museum.jobs.job import JobError, episode_path, run_job

    old = with_code(monkeypatch, "aaaaaaaaaaaa")
    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path)
    before = {k: episode_path(tmp_path, k).read_bytes() for k in (0, 1)}
    new = with_code(monkeypatch, "bbbbbbbbbbbb")
    cfg.episodes = 4
    with pytest.raises(JobError) as err:
        run_job(cfg, tmp_path)
    assert old in str(err.value) and new in str(err.value) and "resume=false" in str(err.value)
    assert not episode_path(tmp_path, 2).exists()
    assert {k: episode_path(tmp_path, k).read_bytes() for k in (0, 1)} == before
    cfg.resume = False
    run_job(cfg, tmp_path)
    assert [read_summary(episode_path(tmp_path, k))["code"] for k in range(4)] == [new] * 4


def test_resume_keeps_episodes_of_the_same_code(tmp_path, small_cfg, monkeypatch):
    from museum.jobs.job import episode_path, run_job

    with_code(monkeypatch, "aaaaaaaaaaaa")
    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path)
    kept = episode_path(tmp_path, 0).stat().st_mtime_ns
    cfg.episodes = 3
    run_job(cfg, tmp_path)
    assert episode_path(tmp_path, 0).stat().st_mtime_ns == kept
    assert episode_path(tmp_path, 2).is_file()


def report_md(tmp_path, *args) -> tuple[int, str]:
    from museum.analysis.report import main

    status = main([str(tmp_path / "runs"), "--out", str(tmp_path / "out"), *args])
    return status, (tmp_path / "out" / "report.md").read_text()


def test_a_copied_job_is_counted_once_and_the_report_says_where_the_copies_are(tmp_path, small_cfg):
    import shutil

    import pandas as pd

    from museum.jobs.job import run_job

    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path / "runs" / "a" / "job")
    for copy in ("b", "c"):
        shutil.copytree(tmp_path / "runs" / "a", tmp_path / "runs" / copy)
    status, md = report_md(tmp_path)
    assert status == 0
    assert "2 episodes from 1 jobs" in md
    assert len(pd.read_csv(tmp_path / "out" / "episodes.csv")) == 2
    problems = md.split("## Problems")[1]
    assert "set aside 4 duplicate episode(s)" in problems
    assert "runs/b/job" in problems and "runs/c/job" in problems and "runs/a/job" not in problems


def test_another_seed_or_episode_is_not_a_duplicate(tmp_path, small_cfg):
    from museum.jobs.job import run_job

    for name, seed in (("a", 0), ("b", 1)):
        cfg = small_cfg("apf", steps=200, seed=seed)
        cfg.workers = 1
        run_job(cfg, tmp_path / "runs" / name)
    status, md = report_md(tmp_path)
    assert "4 episodes from 2 jobs" in md and "duplicate" not in md


def test_episodes_of_two_codes_in_one_cell_are_pooled_only_when_asked(tmp_path, small_cfg, monkeypatch):
    import pandas as pd

    from museum.jobs.job import run_job

    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    old = with_code(monkeypatch, "aaaaaaaaaaaa")
    run_job(cfg, tmp_path / "runs" / "old")
    new = with_code(monkeypatch, "bbbbbbbbbbbb")
    run_job(cfg, tmp_path / "runs" / "new")
    status, md = report_md(tmp_path)
    problems = md.split("## Problems")[1]
    assert "not pooled" in problems and f"2 of code {old}" in problems and f"2 of code {new}" in problems
    assert "--allow-mixed-code" in problems
    assert not re.search(r"\| apf +\|", md.split("## Problems")[0])  # the cell is in no table
    status, md = report_md(tmp_path, "--allow-mixed-code")
    assert "pooled by --allow-mixed-code" in md.split("## Problems")[1]
    assert re.search(r"\| apf +\|", md.split("## Problems")[0])
    assert set(pd.read_csv(tmp_path / "out" / "episodes.csv")["code"]) == {old, new}


def test_resume_does_not_keep_a_log_whose_full_rate_chunk_is_damaged(tmp_path, small_cfg):
    """The summary chunk reads fine, but a byte of the state chunk changed: the log is redone."""
    from museum.jobs.job import episode_path, run_job
    from museum.logs.reader import data_intact, read_episode

    cfg = small_cfg("apf", steps=2000)
    cfg.workers = 1
    run_job(cfg, tmp_path)
    log = episode_path(tmp_path, 1)
    good = log.read_bytes()
    damaged = bytearray(good)
    damaged[len(good) // 2] ^= 0xFF
    log.write_bytes(bytes(damaged))
    assert read_summary(log)["episode"] == 1 and data_intact(log) is False
    run_job(cfg, tmp_path)
    assert log.read_bytes() == good  # redone: the same seed, the same bytes
    read_episode(log)


@pytest.mark.parametrize(
    "change, named",
    [
        (lambda cfg: setattr(cfg.learn, "alpha", 0.9), "learn.alpha"),
        (lambda cfg: setattr(cfg.scenario, "sense_radius", 1.4), "scenario.sense_radius"),
        (lambda cfg: setattr(cfg, "steps", 300), "steps"),
        (lambda cfg: setattr(cfg, "seed", 7), "seed"),
    ],
)
def test_resume_refuses_logs_of_another_configuration_naming_the_field_and_writing_nothing(
    tmp_path, small_cfg, change, named
):
    from museum.jobs.job import JobError, episode_path, run_job

    cfg = small_cfg("learn", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and "lock" not in p.name}
    change(cfg)
    cfg.episodes = 3
    with pytest.raises(JobError, match="another configuration") as err:
        run_job(cfg, tmp_path)
    assert named in str(err.value) and "resume=false" in str(err.value)
    assert not episode_path(tmp_path, 2).exists()
    after = {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and "lock" not in p.name}
    assert after == before  # nothing run or written


def test_a_job_extended_with_record_events_keeps_its_full_rate_logs_and_the_report_pools_all(
    tmp_path, small_cfg
):
    """record.state is not part of an episode's identity: pipelines.paper --powered extends a job's
    full-rate episodes with event-only ones in the same folder, and the report decides on all of them."""
    from museum.analysis.report import build_report
    from museum.jobs.job import episode_path, run_job
    from museum.logs.reader import LogError, read_episode

    cfg = small_cfg("learn", steps=300)
    cfg.workers = 1
    run_job(cfg, tmp_path / "job")
    first = episode_path(tmp_path / "job", 0).read_bytes()
    cfg.episodes, cfg.record.state = 4, False
    run_job(cfg, tmp_path / "job")
    assert episode_path(tmp_path / "job", 0).read_bytes() == first  # kept, not redone
    read_episode(episode_path(tmp_path / "job", 1))  # full rate
    with pytest.raises(LogError, match="without the full-rate state"):
        read_episode(episode_path(tmp_path / "job", 3))
    assert build_report([tmp_path / "job"], tmp_path / "report") == 4
    md = (tmp_path / "report" / "report.md").read_text()
    assert "in cells that mix configurations or code" not in md and "4 episodes from 1 jobs" in md
