"""Two small outside policies, examples of ``museum.jobs.policy``'s contract (``mode=policy``).

python -m museum.run mode=policy policy.factory=museum.policies:constant
python -m museum.run mode=policy policy.factory=museum.policies:random policy.action_type=velocity
"""

from __future__ import annotations

import numpy as np

RANDOM_STREAM = 100
"""spawn key of the random policy's stream beside the episode's own four (``museum.model.episode.episode_streams``)"""


def constant(env):
    """Every robot always takes the weight of ``learn.weights`` nearest 1 (the potential field's own): with
    the default weights the pure potential field, chosen from outside (discrete actions)."""
    if env.action_type != "discrete":
        raise ValueError("museum.policies:constant chooses a weight; run it with policy.action_type=discrete")
    action = int(np.argmin(np.abs(np.asarray(env.weights) - 1.0)))

    def policy(observations: dict) -> dict:
        return dict.fromkeys(observations, action)

    return policy


def random(env):
    """Every robot takes a uniformly random action of its space at each decision, from a stream of its own
    for the episode (so a seed gives the same actions every time)."""
    rng = np.random.default_rng(np.random.SeedSequence(env.seed, spawn_key=(env.episode, RANDOM_STREAM)))
    n_weights = len(env.weights)

    def policy(observations: dict) -> dict:
        if env.action_type == "discrete":
            return {agent: int(rng.integers(n_weights)) for agent in observations}
        return {agent: rng.uniform(-1.0, 1.0, 2) for agent in observations}

    return policy
