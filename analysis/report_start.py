"""What ``python -m analysis.report`` does before its own imports: read its arguments and, when it will
read logs, start its workers' server.

The report imports pandas and the rest for 0.5-0.7 s before its first stage; its workers' forkserver then
imports pandas, matplotlib and the reader for about 1.6 s before the first log is read, while the other
core has nothing to do. Started first, the server imports beside the report (a cold report 0.3-0.8 s
sooner: docs/performance.md). Only when some log has no row cached beside it, so that a
cached report starts no process. Stdlib only: this runs before anything heavy is imported.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

WORKER_PRELOAD = ("museum.analysis.load", "museum.analysis.figures", "matplotlib.pyplot")
"""what the report's worker processes import once, in the forkserver"""


def looks_count(text: str) -> int:
    """``--looks``: a whole number of at least 1."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed; give the number of looks, a whole number of at least 1"
        )
    return value


def parser() -> argparse.ArgumentParser:
    """The report's command line."""
    ap = argparse.ArgumentParser(description="Build the paper's figures and report from stored episode logs.")
    ap.add_argument("dirs", nargs="+", type=Path, help="run dirs, sweep dirs or a pipeline folder")
    ap.add_argument("--out", type=Path, required=True, help="folder for the report")
    ap.add_argument("--readme", type=Path, help="also write the claims table into this file's claims block")
    ap.add_argument("--timings", action="store_true", help="print the wall time of each stage")
    ap.add_argument("--baseline", metavar="KEY=VALUE", help="the configuration the per-configuration table "
                    "compares the others with (default: the first)")  # fmt: skip
    ap.add_argument("--looks", type=looks_count, default=1, help="decide the claims as one look of a protocol "
                    "that may look this many times (pipelines.paper --powered): each interval at 1 - 0.05 / LOOKS")  # fmt: skip
    ap.add_argument("--allow-mixed-code", action="store_true", help="pool a cell's episodes even when "
                    "different code versions made them (each such cell is listed under Problems)")  # fmt: skip
    return ap


def _no_message(message: str) -> NoReturn:
    raise ValueError(message)


def start_workers_early(argv: Sequence[str]) -> None:
    """Start the workers' forkserver now if the report of ``argv`` will read logs; nothing otherwise, and
    nothing when the arguments are not valid (the report says why) or the server cannot start (the report
    starts it later, or says why)."""
    if {"-h", "--help"} & set(argv):
        return
    ap = parser()
    ap.error = _no_message  # the report itself says what is wrong with its arguments
    try:
        args, _ = ap.parse_known_args(list(argv))
    except ValueError:
        return
    try:
        from museum.analysis.log_files import logs_to_read

        if logs_to_read(args.dirs):
            from museum.pools import start_server

            start_server(WORKER_PRELOAD)
    except (OSError, ValueError):
        pass


def _stopped_while_starting(signum, frame) -> NoReturn:
    import os
    import sys

    print("analysis.report: stopped before it read anything; nothing was written.", file=sys.stderr)
    try:
        from museum.pools import kill_forkserver_now

        kill_forkserver_now()  # it may be importing for seconds yet (no lock taken: this is a signal handler)
    finally:
        os._exit(130)


def stop_quietly_while_starting() -> None:
    """Until the report's ``main`` takes Ctrl-C and SIGTERM over, either ends the process at once with one
    line: a stop during the second of imports before it would be a KeyboardInterrupt traceback."""
    import signal

    signal.signal(signal.SIGINT, _stopped_while_starting)
    signal.signal(signal.SIGTERM, _stopped_while_starting)


def cli() -> None:
    """Console-script entry point (``museum-report``): the early start, then the report."""
    import sys

    stop_quietly_while_starting()
    start_workers_early(sys.argv[1:])
    from museum.analysis.report import main

    sys.exit(main())
