"""``python -m museum.bench``: robot-steps per second of each mode, and the cost of logging.

Runs whole jobs through ``museum.job.run_job`` (the worker pool a sweep uses), so the numbers are what
a researcher gets. Usage: ``python -m museum.bench [--episodes N] [--steps S] [--workers W] [--no-logging]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from museum.config import AdjustMode, ApfMode, Config, ConfigError, LearnMode, RecordConfig, ScenarioConfig
from museum.job import run_job, shutdown_pool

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


def measure(cfg: Config, job_dir: Path | None) -> float:
    """Wall seconds of one job."""
    start = time.perf_counter()
    run_job(cfg, job_dir)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--workers", type=int, default=0, help="0 = one per core")
    ap.add_argument("--no-logging", action="store_true", help="skip the logging-overhead measurement")
    args = ap.parse_args(argv)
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
            cfg = Config(mode=mode, scenario=scenario, record=RecordConfig(format="none"), **base)
            robot_steps = args.episodes * args.steps * scenario.n_robots
            bare = measure(cfg, None)
            line = f"{size:<6}{name:<11}{robot_steps / bare / 1e6:>13.2f} M"
            if not args.no_logging:
                with tempfile.TemporaryDirectory() as tmp:
                    logged = measure(Config(mode=mode, scenario=scenario, **base), Path(tmp))
                line += f"{robot_steps / logged / 1e6:>13.2f} M{100 * (logged / bare - 1):>9.0f}%"
                totals[0] += bare
                totals[1] += logged
            print(line, flush=True)
    if not args.no_logging:
        print(
            f"all jobs: {totals[0]:.2f} s without logs, {totals[1]:.2f} s with MCAP logs (+{100 * (totals[1] / totals[0] - 1):.0f}%)"
        )
    shutdown_pool()


if __name__ == "__main__":
    main()
