"""Is a process still alive, and doing something when it dies: the one place museum asks (temp files of
dead writers, workers outliving their job, a run outliving its pipeline)."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path


def pid_exists(pid: int) -> bool:
    """A process with this pid exists (perhaps as a zombie)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _stat(pid: int) -> tuple[str, str] | None:
    """(state, start time) of a process from /proc, None when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return fields[0], fields[19]


def on_death(pid: int, then: Callable[[], None], every: float = 0.25) -> None:
    """Call ``then`` (in a daemon thread) once process ``pid`` is gone -- or a zombie (killed, not yet
    reaped), or its pid reused by another process; at once if it is gone already."""
    stat = _stat(pid)
    started = stat[1] if stat else None

    def alive() -> bool:
        if started is None:  # no /proc: all we can ask is whether the pid exists
            return pid_exists(pid)
        now = _stat(pid)
        return now is not None and now[0] != "Z" and now[1] == started

    if not alive():
        then()
        return

    def watch() -> None:
        while alive():
            time.sleep(every)
        then()

    threading.Thread(target=watch, daemon=True, name=f"museum-watch-{pid}").start()


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def stop_on_sigterm() -> None:
    """Make SIGTERM stop a job the way Ctrl-C does: finished episodes kept, the rest cancelled. SIGINT is
    set too: a process started in the background of a shell inherits it ignored, and Ctrl-C must work."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_interrupt)
        signal.signal(signal.SIGINT, _raise_interrupt)
