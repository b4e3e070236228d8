"""Replay: a rerun recording built from the MCAP log alone passes `rerun rrd verify`."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from museum.jobs.job import run_job
from tests.conftest import run_module

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def verify(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)


@pytest.fixture
def learn_job(tmp_path, small_cfg):
    cfg = small_cfg("learn", steps=1500)
    cfg.episodes = 1
    cfg.record.format = "mcap_rerun"
    run_job(cfg, tmp_path / "job")
    return tmp_path / "job"


def test_replay_from_the_log_verifies(learn_job, tmp_path):
    out = tmp_path / "replay.rrd"
    proc = run_module("museum.replay", learn_job, "--episode", "0", "--save", out, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 10_000
    checked = verify(out)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    listing = subprocess.run(
        [RERUN, "rrd", "print", str(out)], capture_output=True, text=True, timeout=120
    ).stdout
    for entity in (
        "/world/robots",
        "/world/targets",
        "/world/sensing",
        "/world/observing",
        "/world/arena",
        "/robots/r0/weight",
        "/robots/r1/reward/total",
        "/robots/r0/q/t1r1/large",
        "/robots/decisions",
    ):
        assert entity in listing, entity


def test_native_recording_is_written_and_verifies(learn_job):
    rrd = learn_job / "episodes" / "ep_000.rrd"
    assert rrd.exists()
    assert verify(rrd).returncode == 0


def test_replay_names_a_missing_episode(learn_job):
    proc = run_module("museum.replay", learn_job, "--episode", "7", "--save", "x.rrd", timeout=60)
    assert proc.returncode == 2 and "ep_007.mcap" in proc.stderr and "ep_000.mcap" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_saved_recording_holds_the_blueprint(tmp_path, small_cfg):
    """The .rrd carries museum's layout: arena, weights, per-robot rewards and Q, decisions, cursor on step."""
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from museum.jobs.job import episode_path, run_job
    from museum.logs.reader import read_episode
    from museum.logs.rerun_view import save_rrd

    cfg = small_cfg("learn", steps=800)
    cfg.episodes = 1
    run_job(cfg, tmp_path)
    out = save_rrd(read_episode(episode_path(tmp_path, 0)), tmp_path / "ep.rrd")
    rerun = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    dump = subprocess.run([rerun, "rrd", "print", "-vvv", str(out)], capture_output=True, text=True,
                          env={**os.environ, "COLUMNS": "400"}).stdout  # fmt: skip
    assert "Blueprint" in dump and "ViewportBlueprint" in dump
    for name in ("arena", "attraction weights", "r0 reward", "r1 reward", "r0 Q(state, action)", "decisions"):
        assert name in dump, name
    timeline = dump[dump.index("TimePanelBlueprint:timeline") :]
    assert "[step]" in timeline[:4000]


@pytest.mark.parametrize("target", ["the log itself", "another episode log", "a user's file"])
def test_save_never_overwrites_a_log_or_a_file_that_is_not_a_recording(learn_job, tmp_path, target):
    from museum.jobs.job import episode_path

    log = episode_path(learn_job, 0)
    save = {"the log itself": log, "another episode log": tmp_path / "other.mcap", "a user's file": tmp_path / "thesis.tex"}[target]  # fmt: skip
    if target == "another episode log":
        shutil.copyfile(log, save)
    elif target == "a user's file":
        save.write_text("chapter 1")
    before = save.read_bytes()
    proc = run_module("museum.replay", str(log), "--save", str(save), cwd=tmp_path)
    assert proc.returncode == 2 and "--save" in proc.stderr and "Traceback" not in proc.stderr
    assert save.read_bytes() == before


def test_save_replaces_a_recording(learn_job, tmp_path):
    from museum.jobs.job import episode_path

    out = tmp_path / "again.rrd"
    shutil.copyfile(episode_path(learn_job, 0).with_suffix(".rrd"), out)
    proc = run_module("museum.replay", str(episode_path(learn_job, 0)), "--save", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert verify(out).returncode == 0


def test_replay_of_a_log_without_the_full_rate_state_says_how_to_get_one(tmp_path, small_cfg):
    cfg = small_cfg("apf", steps=300)
    cfg.episodes, cfg.record.state = 1, False
    run_job(cfg, tmp_path / "job")
    proc = run_module("museum.replay", tmp_path / "job", "--episode", "0", "--save", tmp_path / "ep.rrd")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "record=mcap" in proc.stderr and "bit for bit" in proc.stderr
    assert not (tmp_path / "ep.rrd").exists()
