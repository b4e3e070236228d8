"""Stops everywhere: Ctrl-C and SIGTERM of the report end within a second with one line and exit 130,
leaving the earlier report whole; kill -9 leaves no process behind (its workers and their server die too)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# deadlines: `make test` runs these alone, last (timed); the other interpreters of CI, which run beside it at a
# lower priority, leave them out (slow), as they do the fault cases
pytestmark = [pytest.mark.timed, pytest.mark.slow]


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> Path:
    """Enough logs that a cold report reads in its worker pool for a while (about two seconds here)."""
    from tests.conftest import run_module

    root = tmp_path_factory.mktemp("stops")
    done = run_module("museum.run", "-m", "mode=apf,selective", "episodes=30", "steps=1000",
                      f"hydra.sweep.dir={root}/sweep", "progress=false", cwd=root, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return root / "sweep"


def living(session: int) -> list[int]:
    """The processes of a session that still run (zombies, which wait only to be reaped, do not count)."""
    out = subprocess.run(["pgrep", "-s", str(session)], capture_output=True, text=True).stdout.split()
    alive = []
    for pid in out:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state != "Z":
            alive.append(int(pid))
    return alive


def ended(proc: subprocess.Popen) -> None:
    """Whatever a test left running of ``proc``'s session, killed, and its pipes closed."""
    for pid in living(proc.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    proc.kill()
    proc.wait()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


def cold_report(logs: Path, out: Path) -> subprocess.Popen:
    """The report on ``logs`` with every row cache removed, in a session of its own, once its workers'
    server runs (so it is in the middle of its work)."""
    for cache in logs.glob("*/episodes/.museum_rows.json"):
        cache.unlink()
    proc = subprocess.Popen(
        [sys.executable, "-m", "museum.analysis.report", str(logs), "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
        start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 30
    while len(living(proc.pid)) < 4 and time.monotonic() < deadline:  # itself, tracker, server, a worker
        time.sleep(0.02)
    time.sleep(0.3)
    return proc


@pytest.mark.parametrize("how", ["Ctrl-C", "SIGTERM"])
def test_a_stopped_report_ends_within_a_second_with_one_line_and_leaves_the_last_report(logs, tmp_path, how):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("the report before")
    proc = cold_report(logs, out)
    began = time.monotonic()
    if how == "Ctrl-C":
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the whole process group
    else:
        proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        ended(proc)
    while living(proc.pid) and time.monotonic() - began < 5:
        time.sleep(0.02)
    took = time.monotonic() - began
    assert proc.returncode == 130, err
    assert took < 1.0, f"{took:.2f} s"
    assert not living(proc.pid)
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "stopped; the report folder holds what it held before" in lines[0], err
    assert (out / "report.md").read_text() == "the report before"


def test_kill_9_of_the_report_leaves_no_process(logs, tmp_path):
    proc = cold_report(logs, tmp_path / "out")
    assert len(living(proc.pid)) >= 3
    began = time.monotonic()
    proc.kill()
    proc.wait()
    proc.stderr.close()
    while living(proc.pid) and time.monotonic() - began < 5:
        time.sleep(0.02)
    assert not living(proc.pid), [Path(f"/proc/{p}/cmdline").read_text() for p in living(proc.pid)]
    assert time.monotonic() - began < 1.0


@pytest.mark.parametrize("how", ["Ctrl-C", "SIGTERM"])
def test_a_stopped_catalog_ends_within_a_second_with_one_line(tmp_path, how):
    """museum-runs over thousands of jobs it has not cached, stopped mid-listing."""
    import json
    from dataclasses import asdict

    from museum.config import Config, LearnMode

    config = asdict(Config(mode=LearnMode(), episodes=2))  # a job.json of every field, as jobs write it
    info = json.dumps({"status": "complete", "planned": 2, "config": config}, indent=1)
    for k in range(4000):
        job = tmp_path / "runs" / f"sweep{k // 100}" / f"{k % 100}_job"
        (job / "episodes").mkdir(parents=True)
        (job / "job.json").write_text(info)
        (job / "summary.csv").write_text("episode,seed,waste_pct\n0,0,10.0\n1,0,12.0\n")
    proc = subprocess.Popen(
        [sys.executable, "-m", "museum.analysis.runs", str(tmp_path / "runs"), "--format", "csv"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
        start_new_session=True,
    )  # fmt: skip
    time.sleep(0.8)
    assert proc.poll() is None, "the listing ended before it could be stopped"
    began = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT) if how == "Ctrl-C" else proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - began < 1.0
    assert proc.returncode == 130 and err.strip() == "museum-runs: stopped.", err


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.15])
def test_a_stop_as_a_run_ends_is_its_exit_status_or_one_line_never_a_silent_kill(tmp_path, delay):
    proc = subprocess.Popen(
        [sys.executable, "-m", "museum.run", "episodes=2", "steps=200", "workers=1", "progress=false",
         f"hydra.run.dir={tmp_path}/run"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    while "(2 episodes)" not in (line := proc.stdout.readline()):
        assert line, "the run printed no table"
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    proc.stdout.close()
    assert proc.returncode in (0, 130), (proc.returncode, err)
    assert "Exception ignored" not in err and "Traceback" not in err
    assert proc.returncode == 0 or err.strip().endswith("rerun the same command to resume.")
