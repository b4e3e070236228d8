"""``python -m pipelines.paper [--out DIR] [--fresh] [overrides ...]``: the whole paper in one folder.

Runs the ``paper_simplest`` and ``paper_extended`` sweeps (Hydra multiruns into DIR/simplest and
DIR/extended), then the report into DIR/report. Rerunning resumes: complete episode logs are kept and
skipped (the sweep dirs are fixed, so the same jobs land in the same dirs); ``--fresh`` starts over.
Extra arguments are Hydra overrides for both sweeps, e.g. ``episodes=10 steps=5000``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Reproduce the paper: both sweeps, then the report.")
    ap.add_argument("--out", type=Path, default=Path("outputs/paper"), help="folder for everything")
    ap.add_argument("--fresh", action="store_true", help="delete DIR's earlier results first")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for both sweeps")
    args = ap.parse_args(argv)
    if args.fresh and args.out.exists():
        shutil.rmtree(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    for preset in ("simplest", "extended"):
        cmd = [
            sys.executable,
            "-m",
            "museum.run",
            "-m",
            f"experiment=paper_{preset}",
            f"hydra.sweep.dir={args.out / preset}",
            *args.overrides,
        ]
        print(f"[paper] {' '.join(cmd[2:])}", flush=True)
        try:
            proc = subprocess.run(cmd)
        except KeyboardInterrupt:
            print("[paper] interrupted; finished episodes are kept, rerun to resume", file=sys.stderr)
            return 130
        if proc.returncode != 0:
            print(f"[paper] the {preset} sweep failed (exit {proc.returncode})", file=sys.stderr)
            return proc.returncode
    from analysis.report import main as report

    status = report(
        [str(args.out / "simplest"), str(args.out / "extended"), "--out", str(args.out / "report")]
    )
    print(f"[paper] done in {time.perf_counter() - start:.0f} s: {args.out / 'report' / 'report.html'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
