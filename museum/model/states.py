"""The learning state of a robot: (targets detected, robots detected), each capped, as one index.

The one home of the formula: the compiled kernel compiles these same functions (``museum.model.kernel``), and
the reference, the episode summary, the logs and the analysis call them from Python.
"""

from __future__ import annotations


def state_index(targets: int, robots: int, cap_t: int, cap_r: int) -> int:
    """Index of the state (targets, robots) after capping: ``min(targets, cap_t) * (cap_r + 1) + min(robots, cap_r)``."""
    return min(targets, cap_t) * (cap_r + 1) + min(robots, cap_r)


def state_counts(state: int, cap_r: int) -> tuple[int, int]:
    """(targets, robots) of a state index."""
    return state // (cap_r + 1), state % (cap_r + 1)


def n_states(cap_t: int, cap_r: int) -> int:
    """How many learning states there are."""
    return (cap_t + 1) * (cap_r + 1)
