"""Per-episode metrics (docs/spec.md "Metrics"), computed from what each robot observed at each step.

The same functions serve the simulator's summary and the analysis stage, which recomputes them from the
``/world/state`` observation masks stored in the logs.
"""

from __future__ import annotations

import numpy as np

METRIC_NAMES = ("track_pct", "waste_pct", "tracked_targets", "busy_robots")
# slots of the kernel's running sums (museum.kernel adds to them each step; metrics_from_sums reads them)
SUM_TRACK_FRACTION, SUM_WASTE_STEPS, SUM_TRACKED, SUM_BUSY = range(4)
N_SUMS = 4


def observers_per_target(observed: np.ndarray, n_targets: int) -> np.ndarray:
    """(steps, n_targets) count of robots observing each target, from (steps, n_robots) bit masks."""
    bits = (observed[:, :, None].astype(np.uint64) >> np.arange(n_targets, dtype=np.uint64)) & np.uint64(1)
    return bits.sum(axis=1).astype(np.int64)


def popcount(masks: np.ndarray) -> np.ndarray:
    """Set bits of each uint32 mask (the SWAR bit count: no per-bit expansion, works on any numpy)."""
    x = masks.astype(np.uint32)
    x = x - ((x >> np.uint32(1)) & np.uint32(0x55555555))
    x = (x & np.uint32(0x33333333)) + ((x >> np.uint32(2)) & np.uint32(0x33333333))
    x = (x + (x >> np.uint32(4))) & np.uint32(0x0F0F0F0F)
    return ((x * np.uint32(0x01010101)) >> np.uint32(24)).astype(np.int64)


def episode_metrics(observed: np.ndarray, n_targets: int) -> dict[str, float]:
    """The four metrics of one episode from its (steps, n_robots) observation bit masks.

    track_pct: mean % of targets observed by >= 1 robot; waste_pct: % of steps in which some target is
    observed by >= 2 robots; tracked_targets: mean number of targets observed; busy_robots: mean number of
    robots observing >= 1 target. Computed on the masks themselves, one pass per robot (the same numbers
    as counting ``observers_per_target``, which expands every bit and is 10x slower).
    """
    observed = np.asarray(observed, dtype=np.uint32)
    once = np.zeros(observed.shape[0], dtype=np.uint32)  # targets seen by at least one robot so far
    twice = np.zeros(observed.shape[0], dtype=np.uint32)  # ... by at least two
    for i in range(observed.shape[1]):
        twice |= once & observed[:, i]
        once |= observed[:, i]
    seen = popcount(once)
    return {
        "track_pct": 100.0 * float(np.mean(seen / n_targets)),
        "waste_pct": 100.0 * float(np.mean(twice != 0)),
        "tracked_targets": float(np.mean(seen)),
        "busy_robots": float(np.mean((observed != 0).sum(axis=1))),
    }


def metrics_from_sums(sums: np.ndarray, steps: int) -> dict[str, float]:
    """The four metrics from the kernel's running sums (track fraction, waste steps, tracked, busy)."""
    return {
        "track_pct": 100.0 * float(sums[SUM_TRACK_FRACTION]) / steps,
        "waste_pct": 100.0 * float(sums[SUM_WASTE_STEPS]) / steps,
        "tracked_targets": float(sums[SUM_TRACKED]) / steps,
        "busy_robots": float(sums[SUM_BUSY]) / steps,
    }


def learned_weight_summary(greedy_actions: np.ndarray, action_weights: np.ndarray) -> dict[str, float]:
    """Weight difference between robots in state (1, 1) from their greedy actions there.

    weight_diff_level: max - min action index (0/1/2 with three actions); weight_diff: in weight units;
    tracker: index of the robot with the largest weight, -1 on a tie.
    """
    weights = action_weights[greedy_actions]
    top = np.flatnonzero(weights == weights.max())
    return {
        "weight_diff_level": int(greedy_actions.max() - greedy_actions.min()),
        "weight_diff": float(weights.max() - weights.min()),
        "tracker": int(top[0]) if top.size == 1 else -1,
    }
