"""Atomic file writes: a temporary file beside the target, renamed over it only when complete."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from museum.files.procs import pid_exists


@contextmanager
def atomic_open(path: str | Path) -> Iterator[BinaryIO]:
    """Open a binary temporary file for ``path``; rename it to ``path`` on success, remove it on error.

    A crash or exception leaves ``path`` as it was (absent or the previous complete version).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as stream:
            yield stream
        os.replace(tmp, path)
    except OSError as err:
        if err.filename is None:  # a failed write() names no file: say which one (disk full, ...)
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise
    finally:
        if tmp.exists():
            tmp.unlink()


def write_atomic(path: str | Path, data: bytes | str) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` atomically."""
    with atomic_open(path) as stream:
        stream.write(data.encode() if isinstance(data, str) else data)


def os_error_text(err: OSError) -> str:
    """One line for an environment fault: the path and the system's words ('No space left on device')."""
    path = f" {err.filename}" if err.filename else ""
    reason = err.strerror or str(err)
    return f"cannot write or read{path}: {reason}"


def remove_stale_temp_files(folder: Path) -> list[Path]:
    """Remove ``.NAME.tmp<pid>`` files of ``atomic_open`` whose process is gone (killed mid-write).

    Files of a live process are kept: another run may be writing them right now."""
    removed = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for path in entries:
        name = path.name
        if not name.startswith(".") or ".tmp" not in name:
            continue
        pid = name.rsplit(".tmp", 1)[1]
        if pid.isdigit() and not pid_exists(int(pid)) and path.is_file():
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed
