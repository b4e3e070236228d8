"""``python -m pipelines.independent_q [--episodes N] [overrides ...]``: independent tabular Q-learners on
``museum.env``, written against the PettingZoo API only, beside the built-in ``learn`` mode.

Each robot learns its own Q(state, weight) within each episode, as the paper's learners do, from the env's
'paper' observation and reward; it picks a weight every ``--decision-steps`` steps, epsilon-greedy.
Prints the waste and tracking of both, episode by episode (same seeds: the same targets).
"""

import argparse

import numpy as np

from museum.config import compose
from museum.env import parallel_env


def q_learning_episode(env, seed, episode, alpha=0.3, gamma=0.9, epsilon=0.1):
    """One episode of independent Q-learners; returns the env's final infos of robot_0 (the metrics)."""
    rng = np.random.default_rng([seed, episode])
    obs, _ = env.reset(seed=seed, options={"episode": episode})
    n_s, n_a = env.observation_space(env.agents[0]).n, env.action_space(env.agents[0]).n
    q = {agent: np.full((n_s, n_a), 10.0) for agent in env.agents}
    info = {}
    while env.agents:
        actions = {}
        for agent in env.agents:
            values = q[agent][obs[agent]]
            explore = rng.random() < epsilon
            actions[agent] = int(rng.integers(n_a)) if explore else int(np.argmax(values))
        new_obs, rewards, _, truncations, infos = env.step(actions)
        for agent, action in actions.items():
            s, s_next = obs[agent], new_obs.get(agent, obs[agent])
            target = rewards[agent] + (0.0 if truncations[agent] else gamma * q[agent][s_next].max())
            q[agent][s, action] += alpha * (target - q[agent][s, action])
        obs, info = new_obs, infos["robot_0"]
    return info


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. scenario=extended")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--decision-steps", type=int, default=10)
    args = ap.parse_args(argv)
    cfg = compose([*args.overrides, "mode=learn", "record=none"])
    env = parallel_env(cfg, decision_steps=args.decision_steps)
    from museum.model.episode import run_episode  # the built-in learner, for comparison only

    print(
        f"{'episode':>8}{'env Q waste %':>15}{'learn waste %':>15}{'env Q track %':>15}{'learn track %':>15}"
    )
    mine, theirs = [], []
    for k in range(args.episodes):
        a, b = q_learning_episode(env, cfg.seed, k), run_episode(cfg, k).metrics
        mine.append(a)
        theirs.append(b)
        print(
            f"{k:>8}{a['waste_pct']:>15.1f}{b['waste_pct']:>15.1f}{a['track_pct']:>15.1f}{b['track_pct']:>15.1f}"
        )
    for name, rows in (("env Q", mine), ("learn", theirs)):
        waste, track = np.mean([r["waste_pct"] for r in rows]), np.mean([r["track_pct"] for r in rows])
        print(f"mean {name}: waste {waste:.1f} %, track {track:.1f} %")


if __name__ == "__main__":
    main()
