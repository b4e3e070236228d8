"""museum: multi-robot concurrent reinforcement learning for the museum problem, reproduced.

The data flows one way, config -> simulation -> log -> analysis, and the package reads the same way:

- ``museum.config``: the configuration's schema, defaults and checks, shared by every part;
- ``museum.model``: one episode (the compiled kernel, its plain-Python twin, the draws, the metrics);
- ``museum.logs``: an episode's MCAP log, and its rerun view;
- ``museum.env``: the same world as a PettingZoo environment, for other learners (``museum.policies``:
  two example policies);
- ``museum.jobs``: a Hydra job's episodes on a pool of workers, resumed, recorded and tracked;
- ``museum.files``: what museum keeps on disk (atomic writes, the one-writer lock, the record of what it
  wrote);
- ``museum.analysis`` and ``museum.pipelines`` (the repository's ``analysis/`` and ``pipelines/``): the
  report, the run catalog, and the paper's protocol.

Entry points: ``python -m museum.run`` (Hydra app), ``museum.replay``, ``museum.bench``; ``analysis.report``,
``analysis.runs``; ``pipelines.paper``. Importing this package loads nothing heavy.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("museum")
except PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"
