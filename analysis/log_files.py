"""Where the episode logs under some dirs are (the standard library only)."""

from __future__ import annotations

import os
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
