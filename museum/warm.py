"""Importing this module loads the compiled episode kernel (numba's cache) and the log writer.

It exists for ``museum.pools``: the forkserver imports it once, and every episode worker forked from the
server starts with the kernel in memory instead of loading it again. Nothing else imports it.
"""

import signal

# Ctrl-C reaches the whole process group, the forkserver too, which ignores SIGINT only once this preload
# is done: a Ctrl-C in the second or two it takes would print a KeyboardInterrupt traceback from the server
signal.signal(signal.SIGINT, signal.SIG_IGN)

from museum.config import Config, LearnMode, RecordConfig  # noqa: E402
from museum.episode import run_episode  # noqa: E402
from museum.logs import writer  # noqa: E402, F401  (imported for the workers that write logs)

# one step of one episode: the kernel has a single signature, so this loads the one every run uses
run_episode(Config(mode=LearnMode(), steps=1, episodes=1, record=RecordConfig(format="none")), 0, record=True)

from museum.provenance import code_digest  # noqa: E402

code_digest()  # every worker forked from the server has the code version already (it reads the sources)
