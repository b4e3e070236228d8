import subprocess
import sys

import pytest

from museum.config import AdjustMode, ApfMode, Config, LearnMode, ScenarioConfig
from pipelines.faults import run_module  # noqa: F401 -- the one command-line helper, shared with the fault cases

# the episode kernel (museum.warm: what every episode worker loads) and the env's entry points
WARM_KERNEL = """
import museum.warm
from museum.config import Config, LearnMode
from museum.env import parallel_env
parallel_env(Config(mode=LearnMode(), steps=2), observation_type="local").reset(seed=0)
"""


def pytest_sessionstart(session):
    """On several workers (``make test``), compile the kernel into numba's cache (or load it) once, before
    they start. Otherwise the first tests of each worker compile it at the same time, each process for
    itself, and those tests' time limits are spent on a minute or two of compiling on a shared machine."""
    config = session.config
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", default=None):
        return
    print("\nconftest: compiling the kernel, or loading it from numba's cache, before the workers start",
          flush=True)  # fmt: skip
    subprocess.run([sys.executable, "-c", WARM_KERNEL], check=True)


def pytest_collection_modifyitems(config, items):
    """The slow tests first (a stable sort): on several cores (``make test``, each worker taking the next
    test as it frees up) the short ones then fill in around them, instead of one worker being left alone
    with a minute-long test at the end."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture
def small_cfg():
    """A short simplest-scenario config of any mode."""

    def make(mode: str = "learn", steps: int = 2000, **kw) -> Config:
        modes = {
            "apf": ApfMode(),
            "all": AdjustMode(name="all", ratio=0.8),
            "selective": AdjustMode(name="selective", ratio=0.5),
            "learn": LearnMode(),
            "learn_nc": LearnMode(coordination=False),
        }
        return Config(mode=modes[mode], steps=steps, episodes=2, **kw)

    return make


EXTENDED = ScenarioConfig(name="extended", arena=6.0, n_robots=6, n_targets=3)
