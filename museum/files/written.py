"""What museum wrote in a folder, so that it deletes or replaces only that (``pipelines.paper --fresh``, the
report's stale figures).

Each folder museum writes into gets ``.museum_written``: one line per entry written there, a file name or a
folder name with a trailing ``/`` (a folder museum made for its own files). Lines are appended, each in one
``write`` to a file opened for appending, so that the workers of a job may record their logs at the same
time; a line cut short by a crash is ignored. Nothing is ever deleted by a name pattern: only what a
manifest names, and only while it is a regular file (or a folder this emptied).
"""

from __future__ import annotations

import os
from pathlib import Path

WRITTEN = ".museum_written"
BOOKKEEPING = (WRITTEN, ".museum.lock")
"""museum's own files in a folder it writes: the manifest and the folder's lock"""


def record(folder: str | Path, *names: str) -> None:
    """Record that museum wrote ``names`` (relative to ``folder``; ``name/`` for a folder) in ``folder``.
    A disk that cannot take the line leaves the entry unrecorded: --fresh will then keep it, the safe way."""
    new = [n for n in dict.fromkeys(names) if n and "\n" not in n]
    if new:
        known = recorded(folder)  # each name once: a rerun that writes nothing changes nothing
        new = [n for n in new if n not in known]
    if not new:
        return
    line = "".join(f"{name}\n" for name in new)
    try:
        fd = os.open(Path(folder) / WRITTEN, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError:
        return
    try:
        os.write(fd, line.encode())
    except OSError:
        pass
    finally:
        os.close(fd)


def recorded(folder: str | Path) -> set[str]:
    """Every entry museum recorded writing in ``folder`` (complete lines only)."""
    try:
        text = (Path(folder) / WRITTEN).read_text("utf-8", "replace")
    except OSError:
        return set()
    lines = text.split("\n")
    return {name for name in lines[:-1] if name}  # the last piece has no newline: cut short, or empty


def write_recorded(path: str | Path, data: bytes | str) -> None:
    """``museum.files.atomic.write_atomic``, then the file recorded in its folder's manifest."""
    from museum.files.atomic import write_atomic

    path = Path(path)
    write_atomic(path, data)
    record(path.parent, path.name)


def _remove_in(folder: Path, keep: set[Path], left: list[Path], delete: bool) -> bool:
    """Remove (``delete``) or only find what ``folder``'s manifest names, below it first; every other entry
    goes to ``left``. True if ``folder`` is (or would be) empty of all but its bookkeeping."""
    names = recorded(folder)
    empty = True
    for entry in sorted(folder.iterdir()):
        if entry in keep:
            empty = False
        elif entry.name in BOOKKEEPING:
            continue
        elif entry.is_dir() and not entry.is_symlink():
            emptied = _remove_in(entry, keep, left, delete)
            if emptied and f"{entry.name}/" in names:
                if delete:
                    for name in BOOKKEEPING:
                        (entry / name).unlink(missing_ok=True)
                    entry.rmdir()
            else:
                empty = False
                if emptied:
                    left.append(entry)  # an empty folder museum did not make
        elif entry.name in names and entry.is_file() and not entry.is_symlink():
            if delete:
                entry.unlink()
        else:
            empty = False
            left.append(entry)
    return empty


def unrecorded(folder: str | Path, keep: tuple[str | Path, ...] = ()) -> list[Path]:
    """Everything below ``folder`` that no manifest there names (what ``remove_recorded`` would keep)."""
    left: list[Path] = []
    _remove_in(Path(folder), {Path(p) for p in keep}, left, delete=False)
    return left


def remove_recorded(folder: str | Path, keep: tuple[str | Path, ...] = ()) -> list[Path]:
    """Delete every file the manifests below ``folder`` name, and every folder recorded as museum's that
    this empties (with its bookkeeping); ``keep`` are paths left in place (a lock held right now). Returns
    what is left that museum did not record writing, which it never deletes."""
    left: list[Path] = []
    _remove_in(Path(folder), {Path(p) for p in keep}, left, delete=True)
    return left


class OutputSet:
    """Files that are one result (a report's outputs): ``put`` each, then ``commit`` writes them all to
    temporary files beside their places and only then renames them into place, so that a failure (a full
    disk) leaves the previous set whole; and removes the files of the previous set that this one no longer
    holds (``SET_FILE`` names them), nothing else."""

    SET_FILE = ".museum_output_set"

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.files: dict[str, bytes] = {}

    def put(self, name: str, data: bytes | str) -> None:
        self.files[name] = data.encode() if isinstance(data, str) else data

    def previous(self) -> set[str]:
        """The names of the set committed here before (only complete lines)."""
        try:
            lines = (self.folder / self.SET_FILE).read_text("utf-8", "replace").split("\n")
        except OSError:
            return set()
        return {n for n in lines if n and "/" not in n and not n.startswith(".")}

    def commit(self) -> None:
        from museum.files.atomic import write_atomic

        self.folder.mkdir(parents=True, exist_ok=True)
        temps: list[tuple[Path, Path]] = []
        try:
            for name, data in self.files.items():
                tmp = self.folder / f".{name}.tmp{os.getpid()}"
                temps.append((tmp, self.folder / name))
                with open(tmp, "wb") as stream:
                    stream.write(data)
        except OSError as err:
            for tmp, _ in temps:
                tmp.unlink(missing_ok=True)
            if err.filename is None:
                raise OSError(err.errno, err.strerror, str(temps[-1][1])) from err
            raise
        stale = self.previous() - set(self.files)
        names = sorted(self.files)
        record(self.folder, *names, self.SET_FILE)
        for tmp, path in temps:
            os.replace(tmp, path)
        write_atomic(self.folder / self.SET_FILE, "".join(f"{n}\n" for n in names))
        for name in sorted(stale):
            path = self.folder / name
            if path.is_file() and not path.is_symlink():
                path.unlink()
