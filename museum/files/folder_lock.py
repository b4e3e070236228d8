"""One writer per folder: an OS lock on a file in the folder, held while a job, a report or the paper
pipeline writes there.

The lock is ``flock`` on ``.museum.lock``: the kernel releases it when its process ends, however it ends
(kill -9 included), so a lock left by a dead process is simply free -- nothing to detect or clean up. The
file holds the holder's pid and command, so a refused writer can name it. The file itself stays (removing a
lock file another process may be opening would let two writers in).
"""

from __future__ import annotations

import fcntl
import os
import sys
from pathlib import Path

LOCK_FILE = ".museum.lock"


class FolderBusy(Exception):
    """Another live process is writing the folder; the message names it and what to do."""


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip()
    except OSError:
        return "another process"
    pid, _, command = text.partition(" ")
    return f"pid {pid} ({command})" if pid.isdigit() else "another process"


class FolderLock:
    """``with FolderLock(folder, "museum.run"):`` -- or ``acquire()`` / ``release()`` across calls. Raises
    FolderBusy at once, naming the holder, when another process holds the folder's lock."""

    def __init__(self, folder: str | Path, what: str):
        self.folder, self.what = Path(folder), what
        self.fd: int | None = None

    def acquire(self) -> FolderLock:
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.folder / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise FolderBusy(
                f"{self.folder} is being written by {holder}; one writer per folder, so {self.what} did not "
                "start and changed nothing. Wait for it to finish (or stop it), or give another folder."
            ) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()} {self.what} {' '.join(sys.argv[:3])}\n".encode(), 0)
        except OSError:
            pass  # a full disk: the lock holds all the same, a refused writer just cannot name us
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            fd, self.fd = self.fd, None
            try:
                os.ftruncate(fd, 0)
            except OSError:
                pass
            os.close(fd)  # closing the only descriptor releases the flock

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
