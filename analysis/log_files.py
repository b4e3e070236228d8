"""Where the episode logs under some dirs are, and whether a report would read any of them afresh: the
standard library only, so that ``analysis.report_start`` can look before the report's heavy imports.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from pathlib import Path

ROW_CACHE = ".museum_rows.json"
"""the row cache beside each folder of logs (``analysis.load``)"""


def candidates(dirs: Sequence[Path | str]):
    """Every entry that could be a log, as a path string: below a dir, each ``*.mcap`` entry whose name does
    not start with a dot (museum's temporary files); anything else given, as it is."""
    for d in map(str, dirs):
        if os.path.isdir(d):
            # os.walk on strings: pathlib's rglob and resolve cost a tenth of a second per 900 logs
            for root, subdirs, names in os.walk(d, followlinks=True):
                yield from (
                    os.path.join(root, n)
                    for n in subdirs + names
                    if n.endswith(".mcap") and not n.startswith(".")
                )
        else:
            yield d


def find_logs(dirs: list[Path]) -> tuple[list[Path], list[str]]:
    """Every ``*.mcap`` file below the given dirs (or the files themselves), sorted and each once; and a
    problem line for each candidate that is not a readable file (a directory, a broken link)."""
    found: set[str] = set()
    problems: list[str] = []
    for p in candidates(dirs):
        if os.path.isfile(p):
            found.add(os.path.realpath(p))
        else:
            problems.append(f"{p}: not an episode log (a directory or a broken link)")
    return [Path(p) for p in sorted(found)], problems


def logs_to_read(dirs: Sequence[Path]) -> bool:
    """Whether some episode log under ``dirs`` is newer than its folder's row cache, or has none: a quick
    look (file times only, each candidate as found) that can only err towards reading, never towards a
    wrong row -- the report itself checks each cached row against its log."""
    cached: dict[str, int] = {}
    for log in candidates(dirs):
        try:
            st = os.stat(log)
        except OSError:
            continue  # not a log (a broken link, a missing path): the report says so
        if not stat.S_ISREG(st.st_mode):
            continue  # a directory named like a log: likewise
        folder = os.path.dirname(log)
        try:
            if folder not in cached:
                cached[folder] = os.stat(os.path.join(folder, ROW_CACHE)).st_mtime_ns
        except OSError:
            return True  # no row cache
        if st.st_mtime_ns > cached[folder]:
            return True
    return False
