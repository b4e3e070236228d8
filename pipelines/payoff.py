"""``python -m pipelines.payoff [overrides ...]``: the game the two learners play in state (1, 1).

Each robot plays a fixed weight in state (1, 1) (small, mid or large) and "large" in every other state;
nothing learns (alpha 0, no exploration). For each of the 9 pairs it prints the waste %, each robot's
reward per 100 steps (the learners' own TT + NR + SC + WT) and the % of time each spends in (1, 1).
This is what the learning controller can at best discover, and it explains docs/model.md's findings.

    python -m pipelines.payoff                      # the default model
    python -m pipelines.payoff model=literal        # SPEC read literally
"""

from __future__ import annotations

import argparse
import itertools
import sys

import numpy as np

from museum.config import Config, LearnMode
from museum.model.metrics import N_SUMS, SUM_WASTE_STEPS

NAMES = "SML"  # one letter each of museum.config.ACTION_NAMES


def fixed_policy_episode(
    cfg: Config, k: int, pair: tuple[int, int]
) -> tuple[float, list[float], list[float]]:
    """Waste %, reward per 100 steps of each robot, % of steps in (1,1), for one episode of fixed play."""
    from museum.model import episode as ep
    from museum.model import states
    from museum.model.kernel_data import DECISION_COLUMN

    streams = ep.episode_streams(cfg.seed, k)
    scene = ep.initial_scene(cfg, streams)
    p = ep.kernel_params(cfg)._replace(alpha=0.0, explore=0.0, coordination=False)
    n_r, steps = cfg.scenario.n_robots, cfg.steps
    n_s = states.n_states(p.max_targets_state, p.max_robots_state)
    s11 = ep.state_index(cfg, 1, 1)
    trace = ep.new_trace(steps, n_r, cfg.scenario.n_targets, 3, learning=True)
    factors = np.asarray(ep.speed_factors(cfg), dtype=np.float64)
    memory = ep.new_memory(n_r, n_s, ep.action_weights(cfg), 0.0, trace.decisions, streams.explore,
                           n_targets=ep.onset_targets(p, cfg.scenario.n_targets), speed_factor=factors)  # fmt: skip
    memory.q[:, :, 2] = 1.0  # large everywhere: the greedy action, and alpha 0 keeps it so
    for i, a in enumerate(pair):
        memory.q[i, s11] = 0.0
        memory.q[i, s11, a] = 1.0
    sums = np.zeros(N_SUMS)
    world = ep.new_world(scene, streams, factors * cfg.scenario.robot_speed)
    ep.simulate(p, steps, world, memory, sums, trace)
    d = trace.decisions[: memory.n_decisions[0]]
    robot, reward = DECISION_COLUMN["robot"], DECISION_COLUMN["reward"]
    pay = [100 * d[d[:, robot] == i, reward].sum() / steps for i in range(n_r)]
    return 100 * sums[SUM_WASTE_STEPS] / steps, pay, (100 * (trace.state == s11).mean(axis=0)).tolist()


def _cell(args):
    cfg, pair, episodes = args
    runs = [fixed_policy_episode(cfg, k, pair) for k in range(episodes)]
    return (
        pair,
        np.mean([r[0] for r in runs]),
        np.mean([r[1] for r in runs], axis=0),
        np.mean([r[2] for r in runs], axis=0),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Payoffs of fixed weight pairs in state (1,1).")
    ap.add_argument("overrides", nargs="*")
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args(argv)
    from museum.config import compose

    for team in ("homogeneous", "heterogeneous"):
        cfg = compose([*args.overrides, "mode=learn_nc", f"team={team}", "record=none"])
        if not isinstance(cfg.mode, LearnMode) or len(cfg.learn.weights) != 3 or cfg.scenario.n_robots != 2:
            print(
                "pipelines.payoff: needs the simplest scenario (2 robots) and three weights", file=sys.stderr
            )
            return 2
        from museum.jobs.pools import process_pool

        with process_pool(2, preload=("museum.jobs.warm",)) as pool:
            cells = list(
                pool.map(
                    _cell, [(cfg, pair, args.episodes) for pair in itertools.product(range(3), repeat=2)]
                )
            )
        print(f"{team} (weights {cfg.learn.weights}); reward per 100 steps, % of time in (1,1)")
        for (a0, a1), waste, pay, in11 in cells:
            print(f"  r0 {NAMES[a0]} r1 {NAMES[a1]}: waste {waste:5.1f}  reward r0 {pay[0]:6.2f} r1 {pay[1]:6.2f}"
                  f"  in (1,1) {in11[0]:4.1f} {in11[1]:4.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
