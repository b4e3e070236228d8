"""``python -m museum.bench``: robot-steps per second of each mode, and the cost of logging.

Runs whole jobs through ``museum.jobs.job.run_job`` (the worker pool a sweep uses), so the numbers are what
a researcher gets. Usage: ``python -m museum.bench [--episodes N] [--steps S] [--workers W] [--no-logging]``.

After the table, the same model's plain-Python potential-field step (``museum.model.python_step``: apf at
12 robots / 3 targets, one core) is timed in the same run, and the kernel's learn and apf 12/3 rates are
printed as multiples of it. ``RATIO_ROUNDS`` rounds each time the two kernel jobs and then the plain step;
the multiple is the kernel's fastest round over the plain step's fastest (as ``timeit`` and ``--scale``
take the fastest: on this machine a 0.2 s job swings by a third or more from one second to the next, and
only ever slower), then each round's own multiple, their median and range.

``--scale`` instead times learn mode on one core without logs at 12, 48, 192, 768 and 3072 robots at the
extended scenario's density (12 robots on 6 m x 6 m: the arena side scaled with sqrt(n / 12)) and n / 4
targets, and prints the cost per robot-step against 12 robots (the episode's placement and allocation, timed
by a one-step episode, are not counted), the fastest of ``SCALE_ROUNDS`` rounds over every size.

``--env`` instead times the PettingZoo environment (``museum.env``) at 12 robots, random discrete actions,
for ``decision_steps`` 1 and 100, in agent-steps/s (one agent acting once); with ``--mpe-python PY`` it
also times PettingZoo's MPE2 ``simple_spread`` (v4 in mpe2 1.2, v3 before) (N=12, random actions) with interpreter PY (a venv with
mpe2 installed), in the same run, and prints the ratio.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from museum.config import (
    AdjustMode,
    ApfMode,
    Config,
    ConfigError,
    LearnMode,
    RecordConfig,
    ScenarioConfig,
    density_scenario,
)
from museum.jobs.job import run_job, shutdown_pool

SIZES = {
    "2/1": ScenarioConfig(),
    "12/3": ScenarioConfig(name="extended", arena=6.0, n_robots=12, n_targets=3),
}
MODES = {
    "apf": ApfMode(),
    "all": AdjustMode(name="all", ratio=0.8),
    "selective": AdjustMode(name="selective", ratio=0.5),
    "learn": LearnMode(),
}


def bare(mode: ApfMode | AdjustMode | LearnMode, scenario: ScenarioConfig, base: dict) -> Config:
    """The bench's job of ``mode`` at ``scenario`` without logs."""
    return Config(mode=mode, scenario=scenario, record=RecordConfig(format="none"), **base)


def measure(cfg: Config, job_dir: Path | None) -> float:
    """Wall seconds of one job."""
    start = time.perf_counter()
    run_job(cfg, job_dir)
    return time.perf_counter() - start


ENV_ROBOTS = 12
ENV_SECONDS = 3.0
"""each environment is stepped for about this long (whole episodes, reset included)"""

MPE_SNIPPET = """
import sys, time, numpy as np
try:
    from mpe2 import simple_spread_v4 as simple_spread  # mpe2 1.2
except ImportError:
    from mpe2 import simple_spread_v3 as simple_spread  # mpe2 before 1.2
env = simple_spread.parallel_env(N={n}, max_cycles=25, continuous_actions=False)
rng = np.random.default_rng(0)
obs, _ = env.reset(seed=0)
steps, start = 0, time.perf_counter()
while time.perf_counter() - start < {seconds}:
    if not env.agents:
        env.reset()
    acts = rng.integers(0, 5, len(env.agents))
    env.step({{a: int(x) for a, x in zip(env.agents, acts)}})
    steps += {n}
print(steps / (time.perf_counter() - start))
"""


def time_env(decision_steps: int, seconds: float = ENV_SECONDS) -> tuple[float, float]:
    """(agent-steps/s, simulated robot-steps/s) of museum.env at ENV_ROBOTS robots, random weight choices."""
    import numpy as np

    from museum.env import parallel_env

    scenario = ScenarioConfig(name="extended", arena=6.0, n_robots=ENV_ROBOTS, n_targets=3)
    env = parallel_env(Config(mode=LearnMode(), scenario=scenario, steps=2000), decision_steps=decision_steps)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 0))  # compile or load outside the timing
    actions = 0
    simulated = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        if not env.agents:
            env.reset()
        t0 = env.t
        env.step({a: int(x) for a, x in zip(env.agents, rng.integers(0, 3, ENV_ROBOTS), strict=True)})
        actions += ENV_ROBOTS
        simulated += (env.t - t0) * ENV_ROBOTS
    wall = time.perf_counter() - start
    return actions / wall, simulated / wall


def time_mpe(python: str, seconds: float = ENV_SECONDS) -> float | None:
    """agent-steps/s of MPE2 simple_spread (N=ENV_ROBOTS) under another interpreter, or None."""
    import subprocess

    code = MPE_SNIPPET.format(n=ENV_ROBOTS, seconds=seconds)
    try:
        out = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    except (
        subprocess.CalledProcessError
    ) as err:  # the interpreter's own error (an ImportError, say), not "exit 1"
        last = (err.stderr or "").strip().splitlines()[-1:] or [f"exit {err.returncode}"]
        print(f"museum.bench: MPE2 could not be timed with {python}: {last[0]}", file=sys.stderr)
        return None
    except (OSError, subprocess.SubprocessError) as err:
        print(f"museum.bench: MPE2 could not be timed with {python}: {err}", file=sys.stderr)
        return None
    return float(out.stdout.strip().splitlines()[-1])


PYTHON_SECONDS = 0.6
"""each round times the plain-Python step for about this long"""
RATIO_ROUNDS = 5
"""rounds of (kernel learn 12/3, kernel apf 12/3, plain-Python step) behind the printed multiples"""


def time_python_step(scenario: ScenarioConfig, seconds: float = PYTHON_SECONDS) -> float:
    """Robot-steps/s of the plain-Python potential-field step (``museum.model.python_step``, apf, one core): the
    same model's step in plain Python, for the kernel's rate to be read against."""
    from museum.model.python_step import plain_episode, python_steps

    p, world, wander, targets = plain_episode(Config(mode=ApfMode(), scenario=scenario), 0)
    steps, chunk = 0, 200
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        python_steps(p, chunk, world, wander, targets)
        steps += chunk
    return steps * scenario.n_robots / (time.perf_counter() - start)


SCALE_ROBOTS = (12, 48, 192, 768, 3072)
SCALE_ROBOT_STEPS = 2.7e6
"""work per size in robot-steps (each size runs about as long where the cost per robot-step is flat)"""
SCALE_ROUNDS = 5
"""rounds over every size, each size's fastest run kept. Rounds, not one size's runs in a row: a slow
stretch of this machine (seconds to minutes) then costs each size one of its runs instead of all of one
size's, which moved that size's ratio to 12 robots alone"""


def scale_steps(n: int) -> int:
    """Steps of the --scale episode of n robots: SCALE_ROBOT_STEPS robot-steps, at least 20 steps."""
    return max(20, int(SCALE_ROBOT_STEPS / n))


def scale_rate(n: int) -> float:
    """Robot-steps/s of one learn episode of n robots at the extended density, one core, no logs; the
    episode's placement and allocation (timed by a one-step episode) not counted."""
    from museum.model.episode import run_episode

    scenario = density_scenario(n)
    steps = scale_steps(n)
    start = time.perf_counter()
    run_episode(Config(mode=LearnMode(), scenario=scenario, steps=1), 0)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    run_episode(Config(mode=LearnMode(), scenario=scenario, steps=steps), 0)
    return (steps - 1) * n / (time.perf_counter() - start - setup)


def scale_rates(rate_of: Callable[[int], float] = scale_rate, rounds: int = SCALE_ROUNDS) -> dict[int, float]:
    """The fastest rate of each size in SCALE_ROBOTS over ``rounds`` rounds, each round timing every size
    once, smallest first (``rate_of(n)``: robot-steps/s of one run)."""
    best = dict.fromkeys(SCALE_ROBOTS, 0.0)
    for r in range(rounds):
        print(f"museum.bench --scale: round {r + 1} of {rounds}", file=sys.stderr, flush=True)
        for n in SCALE_ROBOTS:
            best[n] = max(best[n], rate_of(n))
    return best


def bench_scale() -> None:
    """The --scale table: robot-steps/s and ns per robot-step of learn mode, one core, no logs."""
    from museum.model.episode import run_episode

    run_episode(Config(mode=LearnMode(), steps=10), 0)  # compile or load the kernel outside the timings
    rates = scale_rates()
    print(f"{'robots':>7}{'targets':>9}{'arena m':>9}{'steps':>8}{'robot-steps/s':>16}{'ns/robot-step':>15}"
          f"{'vs 12':>8}")  # fmt: skip
    first = rates[SCALE_ROBOTS[0]]
    for n, rate in rates.items():
        scenario = density_scenario(n)
        steps = scale_steps(n)
        print(f"{n:>7}{scenario.n_targets:>9}{scenario.arena:>9.1f}{steps:>8}{rate / 1e6:>14.2f} M"
              f"{1e9 / rate:>15.0f}{first / rate:>7.2f}x")  # fmt: skip


def bench_env(mpe_python: str | None) -> None:
    """The --env table."""
    print(f"museum.env, {ENV_ROBOTS} robots, random discrete actions")
    print(f"{'decision_steps':<16}{'agent-steps/s':>16}{'robot-steps/s':>16}")
    first = None
    for k in (1, 100):
        agent_rate, robot_rate = time_env(k)
        first = first or agent_rate
        print(f"{k:<16}{agent_rate / 1e3:>14.1f} k{robot_rate / 1e6:>14.2f} M", flush=True)
    if mpe_python:
        mpe = time_mpe(mpe_python)
        if mpe is not None:
            print(f"MPE2 simple_spread N={ENV_ROBOTS}: {mpe / 1e3:.1f} k agent-steps/s; "
                  f"museum.env at decision_steps=1 is {first / mpe:.1f}x that")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", action="store_true", help="time the PettingZoo environment instead")
    ap.add_argument("--scale", action="store_true", help="time team sizes 12 to 3072 instead")
    ap.add_argument(
        "--mpe-python", help="with --env: an interpreter with mpe2 installed, to time MPE2 beside it"
    )
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--workers", type=int, default=0, help="0 = one per core")
    ap.add_argument("--no-logging", action="store_true", help="skip the logging-overhead measurement")
    args = ap.parse_args(argv)
    if args.env:
        bench_env(args.mpe_python)
        return
    if args.scale:
        bench_scale()
        return
    try:
        Config(mode=LearnMode(), episodes=args.episodes, steps=args.steps, workers=args.workers)
    except ConfigError as err:
        print(f"museum.bench: {err}", file=sys.stderr)
        sys.exit(2)
    base = dict(episodes=args.episodes, steps=args.steps, workers=args.workers, progress=False, resume=False)
    # compile (or load the cache) and start the pool outside the timings
    run_job(Config(mode=LearnMode(), record=RecordConfig(format="none"), **{**base, "episodes": 2}), None)
    print(f"{'size':<6}{'mode':<11}{'robot-steps/s':>15}{'logged':>15}{'overhead':>10}")
    totals = [0.0, 0.0]
    for size, scenario in SIZES.items():
        for name, mode in MODES.items():
            robot_steps = args.episodes * args.steps * scenario.n_robots
            seconds = measure(bare(mode, scenario, base), None)
            line = f"{size:<6}{name:<11}{robot_steps / seconds / 1e6:>13.2f} M"
            if not args.no_logging:
                with tempfile.TemporaryDirectory() as tmp:
                    logged = measure(Config(mode=mode, scenario=scenario, **base), Path(tmp))
                line += f"{robot_steps / logged / 1e6:>13.2f} M{100 * (logged / seconds - 1):>9.0f}%"
                totals[0] += seconds
                totals[1] += logged
            print(line, flush=True)
    if not args.no_logging:
        print(
            f"all jobs: {totals[0]:.2f} s without logs, {totals[1]:.2f} s with MCAP logs (+{100 * (totals[1] / totals[0] - 1):.0f}%)"
        )
    print(multiples_line(base), flush=True)
    shutdown_pool()


def multiples_line(base: dict) -> str:
    """The kernel's learn and apf 12/3 rates (2 cores, the bench's jobs) as multiples of the plain-Python
    step: over RATIO_ROUNDS rounds that time the three one after the other, fastest over fastest, and the
    median and range of the rounds' own multiples."""
    import statistics

    scenario = SIZES["12/3"]
    robot_steps = base["episodes"] * base["steps"] * scenario.n_robots
    rounds = []
    for _ in range(RATIO_ROUNDS):
        kernel = {
            name: robot_steps / measure(bare(MODES[name], scenario, base), None) for name in ("learn", "apf")
        }
        python = time_python_step(scenario)
        rounds.append((python, kernel["learn"], kernel["apf"]))
    python, learn, apf = (max(column) for column in zip(*rounds, strict=True))

    def per_round(k: int) -> str:
        own = [r[k] / r[0] for r in rounds]
        return f"{statistics.median(own):.0f}x ({min(own):.0f}-{max(own):.0f})"

    return (f"plain-Python potential-field step (museum.model.python_step, apf 12/3, one core): {python / 1e3:.1f} k "
            f"robot-steps/s, the fastest of {RATIO_ROUNDS} rounds; the kernel's learn 12/3 at its fastest is "
            f"{learn / python:.0f}x that, its apf 12/3 {apf / python:.0f}x; round by round (the kernel's two "
            f"jobs, then the plain step), the median and range: learn {per_round(1)}, apf {per_round(2)}")  # fmt: skip


if __name__ == "__main__":
    main()
