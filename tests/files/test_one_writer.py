"""One writer per folder: a job dir, a report's --out and a paper --out are locked while written; a second
writer is refused at once naming the holder's pid, and a lock whose holder died is free."""

import os
import signal
import subprocess
import sys
import time

import pytest

from museum.files.folder_lock import LOCK_FILE, FolderBusy, FolderLock
from tests.conftest import run_module

HOLD = """
import sys, time
from museum.files.folder_lock import FolderLock
FolderLock(sys.argv[1], "a test holder").acquire()
print("holding", flush=True)
time.sleep(600)
"""


@pytest.fixture
def held(tmp_path):
    """A folder whose lock another live process holds; yields (folder, process)."""
    folder = tmp_path / "busy"
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "holding"
    yield folder, proc
    proc.kill()
    proc.wait()
    proc.stdout.close()


def test_a_second_lock_is_refused_at_once_naming_the_holder(held):
    folder, proc = held
    began = time.monotonic()
    with pytest.raises(FolderBusy) as err:
        FolderLock(folder, "the second writer").acquire()
    assert time.monotonic() - began < 1.0
    assert f"pid {proc.pid}" in str(err.value) and "the second writer did not start" in str(err.value)


def test_a_lock_left_by_a_killed_process_is_taken_over(held):
    folder, proc = held
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (folder / LOCK_FILE).is_file()  # what it left ...
    with FolderLock(folder, "the next writer"):  # ... holds no one out
        assert f"{os.getpid()} the next writer" in (folder / LOCK_FILE).read_text()


def test_a_job_into_a_folder_being_written_is_refused_and_writes_nothing(held, small_cfg):
    from museum.jobs.job import JobError, run_job

    folder, proc = held
    with pytest.raises(JobError, match=f"pid {proc.pid}"):
        run_job(small_cfg("apf", steps=100), folder)
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_FILE]


def test_the_job_releases_its_lock_when_it_ends(tmp_path, small_cfg):
    from museum.jobs.job import run_job

    cfg = small_cfg("apf", steps=100)
    cfg.workers = 1
    run_job(cfg, tmp_path / "job")
    with FolderLock(tmp_path / "job", "after the job"):
        pass


def test_museum_run_into_a_busy_dir_is_one_paragraph_and_exit_1(held):
    folder, proc = held
    done = run_module("museum.run", f"hydra.run.dir={folder}", "episodes=1", "steps=50", cwd=folder.parent,
                      timeout=120)  # fmt: skip
    assert done.returncode == 1 and f"pid {proc.pid}" in done.stderr and "Traceback" not in done.stderr


def test_a_report_into_a_busy_out_is_refused(held, tmp_path, small_cfg, capsys):
    from museum.analysis.report import main
    from museum.jobs.job import run_job

    folder, proc = held
    cfg = small_cfg("apf", steps=100)
    cfg.workers = 1
    run_job(cfg, tmp_path / "runs")
    assert main([str(tmp_path / "runs"), "--out", str(folder)]) == 1
    assert f"pid {proc.pid}" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_FILE]


def test_the_paper_pipeline_into_a_busy_out_is_refused(held, capsys):
    from museum.pipelines.paper import main

    folder, proc = held
    assert main(["--out", str(folder), "episodes=1", "steps=50"]) == 1
    assert f"pid {proc.pid}" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_FILE]
