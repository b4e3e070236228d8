import pytest

from museum.config import AdjustMode, ApfMode, Config, LearnMode, ScenarioConfig
from pipelines.faults import run_module  # noqa: F401 -- the one command-line helper, shared with the fault cases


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
