"""The report's command line before its heavy imports: it takes Ctrl-C and SIGTERM at once, so that a stop
during the second of imports is one line, not a KeyboardInterrupt traceback; then it runs
``museum.analysis.report``. Stdlib only. ``museum-report`` and ``python -m analysis.report`` both start here;
this module imports the report, never the other way round.
"""

from __future__ import annotations

from typing import NoReturn


def _stopped_while_starting(signum, frame) -> NoReturn:
    import os
    import sys

    print("analysis.report: stopped before it read anything; nothing was written.", file=sys.stderr)
    os._exit(130)


def stop_quietly_while_starting() -> None:
    """Until the report's ``main`` takes Ctrl-C and SIGTERM over, either ends the process at once with one
    line."""
    import signal

    signal.signal(signal.SIGINT, _stopped_while_starting)
    signal.signal(signal.SIGTERM, _stopped_while_starting)


def cli() -> None:
    """Console-script entry point (``museum-report``), and ``python -m analysis.report``'s."""
    import sys

    stop_quietly_while_starting()
    from museum.analysis.report import main

    sys.exit(main())
