"""``python -m pipelines.paper [--out DIR] [--fresh] [overrides ...]``: the whole paper in one folder.

Runs the ``paper_simplest`` and ``paper_extended`` sweeps (Hydra multiruns into DIR/simplest and
DIR/extended), then the report into DIR/report. Rerunning resumes: complete episode logs are kept and
skipped (the sweep dirs are fixed, so the same jobs land in the same dirs); ``--fresh`` starts over.
Extra arguments are Hydra overrides for both sweeps, e.g. ``episodes=10 steps=5000`` or
``launcher=joblib``. Ctrl-C or SIGTERM stops cleanly; every finished episode is kept.
"""

from __future__ import annotations

import argparse
import itertools
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PRESETS = ("simplest", "extended")


def planned_episodes(preset: str, overrides: list[str]) -> int:
    """Episodes the preset's sweep will run: jobs (the product of its sweeper params) x episodes."""
    from hydra import compose, initialize_config_dir

    from museum.config import CONF_DIR, register_configs

    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose(
            "config", overrides=[f"experiment=paper_{preset}", *overrides], return_hydra_config=True
        )
    params = cfg.hydra.sweeper.params or {}
    jobs = 1
    for value in params.values():
        jobs *= len(str(value).split(","))
    return jobs * int(cfg.episodes)


def _progress(out: Path, total: int, stop: threading.Event) -> None:
    """One bar for the whole pipeline (episode logs on disk / planned); log lines when not a terminal."""
    count = lambda: sum(1 for _ in itertools.chain(*(out.glob(f"{p}/*/episodes/ep_*.mcap") for p in PRESETS)))  # noqa: E731
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=total, desc="paper", unit="ep", position=1)
        while not stop.wait(0.5):
            bar.n = min(count(), total)
            bar.refresh()
        bar.n = min(count(), total)
        bar.close()
        return
    last = -1
    while not stop.wait(10.0):
        done = count()
        if done != last:
            print(f"[paper] {done}/{total} episodes", flush=True)
            last = done


def _run(cmd: list[str]) -> int:
    """Run a sweep; SIGTERM or Ctrl-C here stops it the same way and waits for it to save its work."""
    proc = subprocess.Popen(cmd)
    try:
        return proc.wait()
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGTERM)
        proc.wait()
        raise


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Reproduce the paper: both sweeps, then the report.")
    ap.add_argument("--out", type=Path, default=Path("outputs/paper"), help="folder for everything")
    ap.add_argument("--fresh", action="store_true", help="delete DIR's earlier results first")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for both sweeps")
    args = ap.parse_args(argv)
    if args.fresh and args.out.exists():
        shutil.rmtree(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    from museum.job import stop_on_sigterm

    stop_on_sigterm()
    start = time.perf_counter()
    total = sum(planned_episodes(p, args.overrides) for p in PRESETS)
    stop = threading.Event()
    watcher = threading.Thread(target=_progress, args=(args.out, total, stop), daemon=True)
    watcher.start()
    try:
        for preset in PRESETS:
            cmd = [sys.executable, "-m", "museum.run", "-m", f"experiment=paper_{preset}",
                   f"hydra.sweep.dir={args.out / preset}", *args.overrides]  # fmt: skip
            print(f"[paper] {' '.join(cmd[2:])}", flush=True)
            status = _run(cmd)
            if status != 0:
                print(f"[paper] the {preset} sweep did not finish whole (exit {status}); see its sweep.json",
                      file=sys.stderr)  # fmt: skip
                return status
    except KeyboardInterrupt:
        print(
            "[paper] stopped; finished episodes are kept, rerun the same command to resume", file=sys.stderr
        )
        return 130
    finally:
        stop.set()
        watcher.join()
    from analysis.report import main as report

    status = report([str(args.out / p) for p in PRESETS] + ["--out", str(args.out / "report")])
    print(f"[paper] done in {time.perf_counter() - start:.0f} s: {args.out / 'report' / 'report.html'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
