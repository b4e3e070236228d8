"""The one place that decides how museum starts worker processes.

``fork`` copies a process that may already run threads (numba, pyarrow, zstd, tqdm start them), and a
child can then hang for ever on a lock some thread held (Python 3.12 warns; 3.14 changes the default on
Linux). Every pool museum makes therefore uses ``forkserver``: a clean single-threaded server process,
started once, forks the workers. It preloads the modules a pool's workers need -- for the episode pool
the compiled kernel itself (``museum.jobs.warm``) -- so a worker starts with them in memory, as a forked
one did. ``spawn`` where there is no forkserver.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

DIE_WITH_OWNER = "MUSEUM_SERVER_DIES_WITH_OWNER"
"""set, to the owner's pid, for a forkserver started from its owner's main thread (``museum.jobs.server_signals``)"""
START_METHOD = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


def cpu_count() -> int:
    """The cores this process may run on (its affinity where the OS has one, e.g. under taskset or a
    container's CPU set), at least 1."""
    import os

    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def context(preload: Sequence[str] = ()) -> multiprocessing.context.BaseContext:
    """The multiprocessing context of every museum pool; ``preload``: modules the server imports once
    (only the first pool of a process starts the server, so its preload is the one that counts)."""
    ctx = multiprocessing.get_context(START_METHOD)
    if START_METHOD == "forkserver":
        ctx.set_forkserver_preload(["museum.jobs.server_signals", *preload])
    return ctx


def start_server(preload: Sequence[str] = ()) -> None:
    """Start the forkserver now (it imports ``preload``), so that the first pool later forks its workers
    at once; nothing where there is no forkserver."""
    context(preload)
    if START_METHOD != "forkserver":
        return
    import signal
    import threading
    from multiprocessing import forkserver

    if threading.current_thread() is not threading.main_thread():
        forkserver.ensure_running()
        return
    # the server is born ignoring Ctrl-C (a disposition exec keeps): the owner decides what Ctrl-C means,
    # and a server interrupted in the middle of its imports would print a traceback
    import os

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ[DIE_WITH_OWNER] = str(os.getpid())  # started from the main thread: it may die with us
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)
        os.environ.pop(DIE_WITH_OWNER, None)


def process_pool(
    workers: int,
    preload: Sequence[str] = (),
    initializer: Callable[..., None] | None = None,
    initargs: tuple = (),
) -> ProcessPoolExecutor:
    """A ProcessPoolExecutor whose workers are started safely (see the module doc), ignore Ctrl-C (their
    owner decides) and die with the process that made the pool (``worker_start``); ``initializer`` then
    runs in each."""
    import os

    start_server(preload)
    return ProcessPoolExecutor(
        workers,
        mp_context=context(preload),
        initializer=worker_start,
        initargs=(os.getpid(), initializer, initargs),
    )


def worker_start(owner: int, initializer: Callable[..., None] | None, initargs: tuple) -> None:
    """Every pool worker, first: ignore Ctrl-C, which reaches the whole process group (the owner stops the
    pool); and never outlive the pool's owner (killed by -9 or the OOM killer). A worker's parent is the
    forkserver, which lives as long as any worker does, so the worker watches the owner itself; the
    kernel's parent-death signal (Linux) covers the forkserver dying too."""
    import ctypes
    import os
    import signal

    from museum.files.procs import on_death

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    on_death(owner, lambda: os._exit(1))
    if initializer is not None:
        initializer(*initargs)


class LazyPool:
    """A ``process_pool`` made on first use (``get``), so work that finds everything cached starts no
    processes; a context manager that shuts the pool down, if one was made."""

    def __init__(self, workers: int, preload: Sequence[str] = ()) -> None:
        self.workers = workers
        self.preload = tuple(preload)
        self._pool: ProcessPoolExecutor | None = None

    def get(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = process_pool(self.workers, self.preload)
        return self._pool

    def start_in_background(self) -> None:
        """Start the workers from a thread, so the caller can work while they import their modules (the
        first pool also starts the forkserver, which imports ``preload`` once)."""
        start_workers_in_background(self.get(), self.workers)

    @property
    def started(self) -> bool:
        return self._pool is not None

    def __enter__(self) -> LazyPool:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        if kind is None:
            pool.shutdown(wait=True, cancel_futures=True)
            return
        # stopped (Ctrl-C, SIGTERM) or failed: the workers' work is of no use now
        stop_now(pool, grace=0.2)


def start_workers_in_background(pool: ProcessPoolExecutor, workers: int) -> None:
    """Have ``pool`` start its ``workers`` processes from a thread (an executor starts one per task
    submitted). A pool shut down meanwhile (Ctrl-C), or whose forkserver was ended (``end_forkserver``),
    just ends the thread, without a traceback."""
    import threading
    from concurrent.futures.process import BrokenProcessPool

    def start() -> None:
        try:
            for _ in range(workers):
                pool.submit(int)
        except (RuntimeError, BrokenProcessPool, EOFError, OSError):  # shut down, or its server ended
            pass

    threading.Thread(target=start, daemon=True).start()


def pool_workers(pool: ProcessPoolExecutor) -> list:
    """The worker processes of ``pool`` (the executor keeps them in its private ``_processes``, which
    ``shutdown`` empties: ask before it; tests/jobs/test_pools.py fails when a Python changes this). Only the
    pool's own: other children of the process -- a library user's, another pool's -- are none of its."""
    try:
        return list((getattr(pool, "_processes", None) or {}).values())
    except RuntimeError:  # the pool's manager thread changed the dict meanwhile
        return []


def terminate_workers(workers: Sequence) -> None:
    """SIGTERM each of ``workers`` (those of a job abandon their episode at the next chunk)."""
    for proc in workers:
        try:
            proc.terminate()
        except (OSError, AttributeError, ValueError):  # gone already, or closed
            pass


WORKER_GRACE = 2.0
"""seconds a stopping pool's workers get to end on their own before they are killed"""


def end_workers(workers: Sequence, grace: float = WORKER_GRACE) -> None:
    """Wait for ``workers`` of a pool that is stopping to end -- SIGTERMed by ``stop_now``, or by CPython
    when the pool broke (one of them was killed) -- and SIGKILL those still alive after ``grace`` seconds.
    A running episode stops at its next chunk and removes its temp file well inside that; a worker wedged
    in C code, or blocked on a queue lock its killed peer held, would otherwise be joined for ever (by the
    pool's manager thread at exit, or by the stop)."""
    import time

    deadline = time.monotonic() + grace
    for proc in workers:
        try:
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.exitcode is None:
                proc.kill()
        except (OSError, ValueError, AttributeError):  # gone already, or closed
            pass


def stop_now(pool: ProcessPoolExecutor, grace: float = WORKER_GRACE) -> None:
    """Stop ``pool`` now: its workers are SIGTERMed, given ``grace`` seconds, then killed; workers the
    server has not forked yet never are (``end_forkserver``); then the pool shuts down, joining its manager
    thread. That join is what lets the interpreter exit quietly: a manager thread still closing its wakeup
    pipe races CPython's exit hook, which writes to it (on 3.11 an ``OSError: [Errno 9]`` traceback)."""
    workers = pool_workers(pool)
    terminate_workers(workers)
    end_workers(workers, grace)
    end_forkserver()
    pool.shutdown(wait=True, cancel_futures=True)


def end_forkserver() -> None:
    """End this process's forkserver now, so that it forks none of the workers still asked of it.

    A worker start waits until the server has forked it, and the server forks only once its preload
    (``museum.jobs.warm``: seconds on a slow machine or a cold cache) is done. A Ctrl-C in that time stops the
    job, the pool goes, and the server would then fork the workers anyway: each fails to open the gone
    pool's semaphores, prints a traceback and holds the terminal's stderr until the server ends. Call this
    only once the pool's started workers have ended (they are the server's children and die with it). The
    next pool starts a new server. Nothing where there is no forkserver."""

    if START_METHOD != "forkserver":
        return
    from multiprocessing import forkserver

    server = forkserver._forkserver
    if not kill_forkserver_now():
        return
    # reap it and forget it, so the next pool starts a new one; a thread starting a worker holds the lock
    # until the dead server fails it, and a stop inside the lock's holder must not wait for itself
    if server._lock.acquire(timeout=1.0):
        try:
            server._stop_unlocked()
        except (OSError, AttributeError):  # gone already (reaped elsewhere), or a Python without it
            pass
        finally:
            server._lock.release()


def kill_forkserver_now() -> bool:
    """SIGKILL this process's forkserver (it ignores SIGINT, and would finish its preload before SIGTERM's),
    taking no lock: safe inside a signal handler. True if there was one."""
    import os
    import signal

    if START_METHOD != "forkserver":
        return False
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid is None:
        return False
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        return False
    return True
