"""Every process pool museum makes is started safely from a process that runs threads (museum.jobs.pools)."""

import re
import threading
from pathlib import Path

import pytest

from museum.jobs.pools import process_pool

ROOT = Path(__file__).resolve().parents[2]


def test_a_pool_starts_cleanly_from_a_process_that_runs_threads():
    """With fork, Python 3.12+ warns that the child may deadlock; forkserver forks only in its own clean
    process. The warning is recorded, not raised: raised inside os.fork it is swallowed, so
    ``filterwarnings = error`` alone would not catch it."""
    import warnings

    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with process_pool(2) as pool:
                assert list(pool.map(abs, [-1, -2, -3])) == [1, 2, 3]
    finally:
        stop.set()
        thread.join()
    assert not [w for w in caught if "multi-threaded" in str(w.message)]


def test_every_pool_goes_through_museum_pools():
    offenders = []
    for path in [*ROOT.glob("museum/**/*.py"), *ROOT.glob("analysis/*.py"), *ROOT.glob("pipelines/*.py")]:
        if path.name == "pools.py":
            continue
        text = path.read_text()
        if re.search(r"ProcessPoolExecutor\(|multiprocessing\.(Pool|Process|get_context)\(", text):
            offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, f"pools made outside museum.jobs.pools: {offenders}"


def test_starting_workers_of_a_pool_already_shut_down_ends_quietly(monkeypatch):
    """Ctrl-C can shut a pool down while its workers are being started from a thread: no traceback."""
    import threading

    from museum.jobs.pools import process_pool, start_workers_in_background

    errors = []
    monkeypatch.setattr(threading, "excepthook", errors.append)
    pool = process_pool(2)
    pool.shutdown()
    before = set(threading.enumerate())
    start_workers_in_background(pool, 2)
    for thread in set(threading.enumerate()) - before:
        thread.join(timeout=10)
    assert errors == []


def test_a_job_queued_on_a_pool_whose_worker_died_still_completes(tmp_path, small_cfg, monkeypatch):
    """In a sweep a job queues its episodes while the job before still runs: when a worker was killed in
    between, the pool is broken before the job submits anything. The job still starts, and finishing it
    replaces the pool and runs every episode. (The broken pool is a stand-in that refuses work as a
    broken ProcessPoolExecutor does: killing a real worker makes CPython's recovery differ by version.)"""
    from concurrent.futures.process import BrokenProcessPool

    import museum.jobs.job as job
    from museum.logs.reader import read_summary

    class BrokenPool:
        def submit(self, *args, **kwargs):
            raise BrokenProcessPool("A child process terminated abruptly")

    cfg = small_cfg("apf", steps=200)
    cfg.episodes, cfg.workers = 4, 2
    job.shutdown_pool()
    monkeypatch.setattr(job, "_POOL", (2, BrokenPool()))
    try:
        running = job.start_job(cfg, tmp_path / "job")
        rows = running.finish()
    finally:
        job.shutdown_pool()
    assert [r["episode"] for r in rows] == [0, 1, 2, 3]
    for k in range(4):
        read_summary(tmp_path / "job" / "episodes" / f"ep_{k:03d}.mcap")


IDLE_WORKER_KILLED = """
import os, signal, sys, time
from pathlib import Path
from museum.config import ApfMode, Config
from museum.jobs.pools import pool_workers
import museum.jobs.job as job

if __name__ == "__main__":
    out = Path(sys.argv[1])
    cfg = Config(mode=ApfMode(), steps=200, episodes=4, workers=2, progress=False)
    job.run_job(cfg, out / "a")
    time.sleep(0.5)  # both workers idle: one reads the call queue, holding its read lock; the other waits for it
    pids = sorted(proc.pid for proc in pool_workers(job._POOL[1]))
    reader = [pid for pid in pids if "pipe" in Path(f"/proc/{pid}/wchan").read_text()]
    os.kill(reader[0], signal.SIGKILL)
    time.sleep(0.5)
    print("rows", len(job.run_job(cfg, out / "b")), flush=True)
"""


SLOW_PRELOAD = """
import signal, time
signal.signal(signal.SIGINT, signal.SIG_IGN)  # as museum.jobs.warm does
time.sleep({seconds})
"""

STOPPED_WHILE_THE_SERVER_PRELOADS = """
import os, signal, sys, threading
from museum.jobs import pools
import museum.jobs.job as job
from museum.config import ApfMode, Config, RecordConfig

if __name__ == "__main__":
    pools.start_server(preload=("slow_preload",))  # the pools of this process fork from this server
    cfg = Config(mode=ApfMode(), steps=500_000_000, episodes=4, workers=2, progress=False,
                 record=RecordConfig(format="none"))
    if sys.argv[1] == "background":
        job.start_pool_in_background(2)  # a sweep starts its workers from a thread
    threading.Timer(0.5, os.killpg, (os.getpgid(0), signal.SIGINT)).start()  # Ctrl-C reaches the group
    try:
        job.run_job(cfg, None)
    except KeyboardInterrupt:
        print("stopped", flush=True)
"""


@pytest.mark.parametrize("starter", ["job", "background"])
def test_ctrl_c_while_the_forkserver_preloads_stops_at_once_and_no_worker_starts_after(tmp_path, starter):
    """A Ctrl-C before the forkserver has finished its preload (a slow machine, a cold cache): the job
    stops at once, and the server does not fork the workers it was asked for once the pool is gone (each
    would print a traceback, failing to open the pool's semaphores, and hold the terminal's stderr)."""
    import subprocess
    import sys
    import time

    preload_seconds = 8.0
    (tmp_path / "slow_preload.py").write_text(SLOW_PRELOAD.format(seconds=preload_seconds))
    script = tmp_path / "stopped.py"
    script.write_text(STOPPED_WHILE_THE_SERVER_PRELOADS)
    t0 = time.monotonic()
    done = subprocess.run(
        [sys.executable, str(script), starter],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
        start_new_session=True,
    )  # fmt: skip (cwd: the server imports slow_preload from there; it ignores the caller's sys.path)
    took = time.monotonic() - t0  # until every process holding its stderr has ended
    assert "stopped" in done.stdout, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert took < preload_seconds, f"the output closed after {took:.1f} s: the forkserver outlived the job"


def test_a_worker_killed_while_idle_neither_stops_the_next_job_nor_hangs_the_process_at_exit(tmp_path):
    """The OOM killer takes an idle worker while it holds the call queue's read lock. The next job replaces
    the pool and completes; the worker left blocked on that lock (it ignores CPython's SIGTERM while idle)
    is killed, so the old pool's manager thread, which joins it, lets the process exit."""
    import subprocess
    import sys

    import pytest

    if not Path("/proc/self/wchan").exists():
        pytest.skip("needs /proc/PID/wchan to find the worker holding the lock")
    script = tmp_path / "idle_kill.py"
    script.write_text(IDLE_WORKER_KILLED)
    try:
        done = subprocess.run(
            [sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=60, cwd=ROOT
        )
    except subprocess.TimeoutExpired as err:
        raise AssertionError(f"the process did not exit: {err.stdout!r}") from err
    assert done.returncode == 0, done.stderr
    assert "rows 4" in done.stdout
    assert "a worker process died" in done.stderr  # the kill did break the pool


def test_a_stopped_pool_has_ended_its_workers_and_its_manager_thread_when_it_returns():
    """A stopped pool (Ctrl-C, SIGTERM, a failure inside ``with LazyPool``) ends its workers itself and
    joins the executor's manager thread before it returns. A manager thread still closing its wakeup pipe
    when the interpreter exits races CPython's exit hook, which writes to that pipe: on 3.11 an
    ``OSError: [Errno 9]`` traceback after the report's one stop line."""
    import multiprocessing

    from museum.jobs.pools import LazyPool, pool_workers

    before = set(threading.enumerate())
    bystander = multiprocessing.get_context("spawn").Process(target=time_sleep, args=(30,))
    bystander.start()  # a child of this process that is no worker of the pool: a stop leaves it alone
    try:
        with pytest.raises(KeyboardInterrupt), LazyPool(2) as pool:
            assert list(pool.get().map(abs, [-1, -2])) == [1, 2]
            workers = pool_workers(pool.get())
            # the executor's private table of its workers, which the stop reads: a Python that changes it
            # fails here, loudly, instead of leaving a stop that kills nothing
            assert len(workers) == 2 and all(
                isinstance(w, multiprocessing.process.BaseProcess) for w in workers
            )
            raise KeyboardInterrupt
        assert bystander.is_alive()
    finally:
        bystander.kill()
        bystander.join()
    assert [t for t in set(threading.enumerate()) - before if t.is_alive()] == []
    assert all(w.exitcode is not None for w in workers)


def time_sleep(seconds: float) -> None:
    import time

    time.sleep(seconds)
