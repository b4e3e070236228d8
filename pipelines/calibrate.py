"""``python -m pipelines.calibrate``: compare model variants on the simplest scenario's claims.

Each variant is a name and Hydra overrides (exactly what ``python -m museum.run`` takes); every variant
runs in both teams, without writing logs, and prints one line per team: track %, waste %, and for
learning the share of equal greedy weights in state (1,1) ("same"), the share where robot 0 has the
larger weight ("r0>"), and the counts of weight-difference levels. This is the tool behind the tables of
docs/model.md; a variant worth keeping becomes a config default and is then checked from stored logs by
``analysis.report``.

    python -m pipelines.calibrate --episodes 30 \\
        "literal: model=literal mode=learn" "default: mode=learn" "nc: mode=learn_nc"
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from museum.config import compose


def summarise(rows: list[dict]) -> str:
    """The line of one variant and team."""
    track = np.mean([r["track_pct"] for r in rows])
    waste = np.mean([r["waste_pct"] for r in rows])
    line = f"track {track:5.1f} waste {waste:5.1f}"
    if rows and "weight_diff_level" in rows[0]:
        levels = np.array([r["weight_diff_level"] for r in rows])
        same = np.mean(levels == 0)
        r0 = np.mean([r["tracker"] == 0 for r in rows])
        line += f" same {same:.2f} r0> {r0:.2f} levels {np.bincount(levels, minlength=3).tolist()}"
    return line


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Compare model variants on the simplest scenario.")
    ap.add_argument("variants", nargs="+", help='"name: override override ..."')
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--teams", default="homogeneous,heterogeneous")
    args = ap.parse_args(argv)
    from museum.config import ConfigError
    from museum.jobs.job import run_job, shutdown_pool

    try:
        for spec in args.variants:
            name, _, rest = spec.partition(":")
            for team in args.teams.split(","):
                overrides = [
                    *rest.split(),
                    f"team={team}",
                    f"episodes={args.episodes}",
                    f"steps={args.steps}",
                    "record=none",
                    "progress=false",
                ]
                try:
                    cfg = compose(overrides)
                except ConfigError as err:
                    print(f"pipelines.calibrate: variant {name!r}: {err}", file=sys.stderr)
                    return 2
                rows = run_job(cfg, None)
                print(f"{name.strip():<32} {team[:3]} {summarise(rows)}", flush=True)
    finally:
        shutdown_pool()
    return 0


if __name__ == "__main__":
    sys.exit(main())
