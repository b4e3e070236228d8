"""Per-episode metrics (docs/spec.md "Metrics"), computed from what each robot observed at each step.

The simulator keeps them as running sums in the kernel (``metrics_from_sums`` reads those); the analysis
recomputes them from the ``/world/state`` observation masks of a log (``episode_metrics``), and
tests/logs/test_logs.py holds the two equal.
"""

from __future__ import annotations

import numpy as np

METRIC_NAMES = ("track_pct", "waste_pct", "tracked_targets", "busy_robots")
# slots of the kernel's running sums (museum.model.kernel adds to them each step; metrics_from_sums reads them)
SUM_TRACK_FRACTION, SUM_WASTE_STEPS, SUM_TRACKED, SUM_BUSY = range(4)
N_SUMS = 4


MASK_BITS = 32
"""targets per observation-mask word: robot i observes target j when bit j % 32 of word j // 32 is set"""


def mask_words(n_targets: int) -> int:
    """uint32 words of one robot's observation mask."""
    return max(1, -(-n_targets // MASK_BITS))


def as_words(observed: np.ndarray) -> np.ndarray:
    """Masks as (steps, n_robots, words) uint32; a (steps, n_robots) array is one word per robot."""
    observed = np.asarray(observed, dtype=np.uint32)
    return observed[:, :, None] if observed.ndim == 2 else observed


def observation_bits(observed: np.ndarray, n_targets: int) -> np.ndarray:
    """(steps, n_robots, n_targets) bool: robot i observes target j in each step, from the bit masks."""
    words = as_words(observed)
    j = np.arange(n_targets)
    return ((words[:, :, j // MASK_BITS] >> (j % MASK_BITS).astype(np.uint32)) & np.uint32(1)).astype(bool)


def observers_per_target(observed: np.ndarray, n_targets: int) -> np.ndarray:
    """(steps, n_targets) count of robots observing each target, from the bit masks (bit by bit)."""
    return observation_bits(observed, n_targets).sum(axis=1).astype(np.int64)


def popcount(masks: np.ndarray) -> np.ndarray:
    """Set bits of each uint32 mask (the SWAR bit count: no per-bit expansion, works on any numpy)."""
    x = masks.astype(np.uint32)
    x = x - ((x >> np.uint32(1)) & np.uint32(0x55555555))
    x = (x & np.uint32(0x33333333)) + ((x >> np.uint32(2)) & np.uint32(0x33333333))
    x = (x + (x >> np.uint32(4))) & np.uint32(0x0F0F0F0F)
    return ((x * np.uint32(0x01010101)) >> np.uint32(24)).astype(np.int64)


def episode_metrics(observed: np.ndarray, n_targets: int) -> dict[str, float]:
    """The four metrics of one episode from its observation bit masks ((steps, n_robots, words), or
    (steps, n_robots) for one word).

    track_pct: mean % of targets observed by >= 1 robot; waste_pct: % of steps in which some target is
    observed by >= 2 robots; tracked_targets: mean number of targets observed; busy_robots: mean number of
    robots observing >= 1 target. Computed on the masks themselves, one pass per robot (the same numbers
    as counting ``observers_per_target``, which expands every bit and is 10x slower).
    """
    words = as_words(observed)
    once = np.zeros((words.shape[0], words.shape[2]), dtype=np.uint32)  # targets seen by >= 1 robot so far
    twice = np.zeros_like(once)  # ... by >= 2
    for i in range(words.shape[1]):
        twice |= once & words[:, i]
        once |= words[:, i]
    seen = popcount(once).sum(axis=1)
    return {
        "track_pct": 100.0 * float(np.mean(seen / n_targets)),
        "waste_pct": 100.0 * float(np.mean((twice != 0).any(axis=1))),
        "tracked_targets": float(np.mean(seen)),
        "busy_robots": float(np.mean((words != 0).any(axis=2).sum(axis=1))),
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
