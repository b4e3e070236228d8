import subprocess
import sys

import numpy as np
import pytest

from museum.config import MODE_SCHEMAS, AdjustMode, ApfMode, Config, LearnMode, ScenarioConfig
from tests.faults import run_module  # noqa: F401 -- the one command-line helper, shared with the fault cases


def pytest_sessionstart(session):
    """On several workers (``make test``), compile the kernel into numba's cache (or load it) once, before
    they start. Otherwise the first tests of each worker compile it at the same time, each process for
    itself, and those tests' time limits are spent on a minute or two of compiling on a shared machine."""
    config = session.config
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", default=None):
        return
    print("\nconftest: compiling the kernel, or loading it from numba's cache, before the workers start",
          flush=True)  # fmt: skip
    subprocess.run([sys.executable, "-m", "museum.run", "--warm"], check=True)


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
        # a mode without a value of its own here (a new controller): its schema's defaults
        schema = modes[mode] if mode in modes else MODE_SCHEMAS[mode](name=mode)
        return Config(mode=schema, steps=steps, episodes=2, **kw)

    return make


EXTENDED = ScenarioConfig(name="extended", arena=6.0, n_robots=6, n_targets=3)


def python_prints(code: str) -> list[str]:
    """What a fresh interpreter prints running ``code``, split on whitespace; it must succeed."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


EDGE_UINTS = [0, 1, 127, 128, 16383, 16384, 2**21 - 1, 2**21, 2**28 - 1, 2**28, 2**32 - 1]
"""every varint length of a uint32, at both ends"""
EDGE_INTS = [-(2**31), -1, 0, 1, 127, 128, 300, 2**31 - 1]
"""int32 values of every wire length: a negative one takes ten bytes"""


def random_block_values(name: str, events: int, first_step: int, rng) -> dict:
    """Values of every field of event block ``name`` (``museum.logs.schemas.MESSAGES``): sorted steps of
    the block, uint32 and int32 values of every varint length, floats with -0.0, NaN and infinity, bools;
    ``q`` three per event. Scalars as ints, columns as numpy arrays."""
    from museum.logs.schemas import MESSAGES

    values: dict = {"first_step": first_step, "n_steps": 1000, "n_actions": 3}
    for field, kind in MESSAGES[name]:
        if not kind.startswith("repeated "):
            continue
        element = kind.removeprefix("repeated ")
        n = 3 * events if field == "q" else events
        if field == "step":
            values[field] = np.sort(rng.integers(first_step, first_step + 1000, n))
        elif element == "uint32":
            values[field] = rng.choice(EDGE_UINTS, n)
        elif element == "int32":
            values[field] = rng.choice(EDGE_INTS, n)
        elif element == "bool":
            values[field] = rng.random(n) < 0.5
        else:
            values[field] = np.r_[rng.normal(size=n) * 1e3, -0.0, np.nan, np.inf][:n]
    return {k: v for k, v in values.items() if k in dict(MESSAGES[name])}


def protobuf_block(name: str, values: dict) -> bytes:
    """Event block ``name`` with ``values`` (``random_block_values``) as the protobuf library serializes it."""
    from museum.logs.schemas import message_class

    return message_class(name)(
        **{k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in values.items()}
    ).SerializeToString()
