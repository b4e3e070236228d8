"""The first module every museum forkserver imports (and nothing else: it changes how the process takes Ctrl-C).

Ctrl-C reaches the whole process group, the server too, which would print a KeyboardInterrupt traceback
from the middle of its other imports (seconds, on a cold start): the pool's owner decides what Ctrl-C
means, so the server ignores it (it is also started with SIGINT ignored: ``museum.jobs.pools.start_server``).
And a server started from its owner's main thread (``DIE_WITH_OWNER`` set) dies with the owner, even by
kill -9, instead of finishing its imports first: the kernel's parent-death signal. (Not for a server
started from another thread: the signal follows the thread that started it, which may end long before.)
"""

import os
import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)

from museum.jobs.pools import DIE_WITH_OWNER  # noqa: E402  (after: the import takes time)

if os.environ.get(DIE_WITH_OWNER) == str(os.getppid()):
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() == 1:  # the owner died before the signal was set
        os._exit(1)
