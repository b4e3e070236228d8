"""museum: multi-robot concurrent reinforcement learning for the museum problem, reproduced.

Entry points: ``python -m museum.run`` (Hydra app), ``museum.replay``, ``museum.bench``; ``analysis.report``;
``pipelines.paper``. Importing this package loads nothing heavy.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("museum")
except PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"
