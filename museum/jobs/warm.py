"""Importing this module loads the compiled episode kernel (numba's cache) and the log writer.

It exists for ``museum.jobs.pools``: the forkserver imports it once, and every episode worker forked from the
server starts with the kernel in memory instead of loading it again. Nothing else imports it.
"""

from museum.config import Config, LearnMode, RecordConfig
from museum.logs import writer  # noqa: F401  (imported for the workers that write logs)
from museum.model.episode import run_episode
from museum.model.provenance import code_digest

# one step of one episode: the kernel has a single signature, so this loads the one every run uses
run_episode(Config(mode=LearnMode(), steps=1, episodes=1, record=RecordConfig(format="none")), 0, record=True)
code_digest()  # every worker forked from the server has the code version already (it reads the sources)
