"""Where the episode logs under some dirs are, and whether a report would read any of them afresh: the
standard library only, so that ``analysis.report_start`` can look before the report's heavy imports.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

ROW_CACHE = ".museum_rows.json"
"""the row cache beside each folder of logs (``analysis.load``)"""


def find_logs(dirs: list[Path]) -> tuple[list[Path], list[str]]:
    """Every ``*.mcap`` file below the given dirs (or the files themselves), sorted; and a problem line for
    each ``*.mcap`` entry that is not a readable file (a directory, a broken link). Names starting with a
    dot (museum's temporary files) are not logs."""
    found: set[str] = set()
    problems: list[str] = []
    for d in dirs:
        d = str(d)
        if os.path.isdir(d):
            # os.walk on strings: pathlib's rglob and resolve cost a tenth of a second per 900 logs
            candidates = [os.path.join(root, name) for root, subdirs, names in os.walk(d, followlinks=True)
                          for name in subdirs + names if name.endswith(".mcap") and not name.startswith(".")]  # fmt: skip
        else:
            candidates = [d]
        for p in candidates:
            if os.path.isfile(p):
                found.add(os.path.realpath(p))
            else:
                problems.append(f"{p}: not an episode log (a directory or a broken link)")
    return [Path(p) for p in sorted(found)], problems


def logs_to_read(dirs: Sequence[Path]) -> bool:
    """Whether some episode log under ``dirs`` is newer than its folder's row cache, or has none: a quick
    look (file times only) that can only err towards reading, never towards a wrong row -- the report
    itself checks each cached row against its log."""
    cached: dict[Path, int] = {}
    for log in find_logs(list(dirs))[0]:
        folder = log.parent
        try:
            if folder not in cached:
                cached[folder] = os.stat(folder / ROW_CACHE).st_mtime_ns
            if os.stat(log).st_mtime_ns > cached[folder]:
                return True
        except OSError:
            return True
    return False
