"""One job: every episode of one configuration, in parallel worker processes, each written to its log.

``run_job`` is the plain function behind ``python -m museum.run``; tests call it directly. A job dir holds
``episodes/ep_<k>.mcap`` (one per episode, written atomically), ``summary.csv`` (one row per episode) and
``job.json`` (config, status, timings). Complete episode logs already in the dir are kept and skipped.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

from museum.atomic import write_atomic
from museum.config import Config, LearnMode
from museum.episode import episode_row, run_episode
from museum.metrics import METRIC_NAMES

log = logging.getLogger("museum")

_POOL: tuple[int, Executor] | None = None


def worker_count(cfg: Config) -> int:
    """Worker processes for a job: cfg.workers, or one per core; never more than the episodes."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, min(cfg.workers or cores, cfg.episodes))


def _pool(n: int) -> Executor:
    """A process pool kept for the life of the process, so a sweep of many jobs starts workers once."""
    global _POOL
    if _POOL is None or _POOL[0] != n:
        if _POOL is not None:
            _POOL[1].shutdown(cancel_futures=True)
        # fork: the workers inherit the compiled kernel instead of importing and loading it again
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        _POOL = (n, ProcessPoolExecutor(n, mp_context=multiprocessing.get_context(method)))
    return _POOL[1]


def shutdown_pool() -> None:
    """Stop the worker processes (cancelling episodes not yet started)."""
    global _POOL
    if _POOL is not None:
        _POOL[1].shutdown(wait=True, cancel_futures=True)
        _POOL = None


def episode_path(job_dir: Path, k: int) -> Path:
    """Where episode k's log lives."""
    return job_dir / "episodes" / f"ep_{k:03d}.mcap"


def run_and_record(cfg: Config, k: int, job_dir: str | None, config_yaml: str | None) -> dict:
    """Worker body: simulate episode k and write its log (when recording); returns its row."""
    recording = job_dir is not None and cfg.record.format != "none"
    result = run_episode(cfg, k, record=recording)
    if recording:
        from museum.logs.writer import write_episode

        path = episode_path(Path(job_dir), k)
        write_episode(path, cfg, result, config_yaml=config_yaml)
        if cfg.record.format == "mcap_rerun":
            # the recording is a view of the log just written, so it can never disagree with it
            from museum.logs.reader import read_episode
            from museum.logs.rerun_view import save_rrd

            save_rrd(read_episode(path), path.with_suffix(".rrd"))
    return episode_row(cfg, result)


def _existing_row(cfg: Config, job_dir: Path, k: int) -> dict | None:
    """The row of a complete episode log already in the job dir, or None to (re)run it."""
    path = episode_path(job_dir, k)
    if not path.exists():
        return None
    from museum.logs.reader import LogError, read_summary

    try:
        summary = read_summary(path)
    except LogError:
        return None
    if summary.get("episode") != k or summary.get("seed") != cfg.seed or summary.get("steps") != cfg.steps:
        return None
    return summary.get("row")


class Progress:
    """A tqdm bar on a terminal; plain log lines (about every 10%) otherwise."""

    def __init__(self, total: int, label: str, enabled: bool = True):
        self.total, self.label, self.done = total, label, 0
        self.start = time.perf_counter()
        self.bar = None
        self.next_line = 0.1
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit="ep", leave=False)

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.total and self.done / self.total >= self.next_line:
            rate = self.done / max(time.perf_counter() - self.start, 1e-9)
            eta = (self.total - self.done) / rate if rate else 0.0
            log.info(f"{self.label}: {self.done}/{self.total} episodes, {rate:.1f} ep/s, ETA {eta:.0f} s")
            while self.next_line <= self.done / self.total:
                self.next_line += 0.1

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def stop_on_sigterm() -> None:
    """Make SIGTERM stop a job the way Ctrl-C does: finished episodes kept, the rest cancelled."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_interrupt)


def run_job(
    cfg: Config,
    job_dir: Path | None,
    config_yaml: str | None = None,
    on_episode: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run every episode of ``cfg`` (resuming from complete logs in ``job_dir``); returns rows by episode.

    ``job_dir=None`` runs without writing anything. ``config_yaml`` is the resolved config to store in
    each log (defaults to the dataclass as YAML).
    """
    start = time.perf_counter()
    rows: dict[int, dict] = {}
    if job_dir is not None:
        job_dir = Path(job_dir)
        (job_dir / "episodes").mkdir(parents=True, exist_ok=True)
        if config_yaml is None:
            from omegaconf import OmegaConf

            config_yaml = OmegaConf.to_yaml(OmegaConf.create(asdict(cfg)))
        if cfg.resume and cfg.record.format != "none":
            for k in range(cfg.episodes):
                row = _existing_row(cfg, job_dir, k)
                if row is not None:
                    rows[k] = row
    todo = [k for k in range(cfg.episodes) if k not in rows]
    label = _label(cfg)
    progress = Progress(len(todo), label, cfg.progress)
    n_workers = worker_count(cfg)
    target_dir = str(job_dir) if job_dir is not None else None
    stop_on_sigterm()
    try:
        if n_workers == 1 or len(todo) <= 1:
            for k in todo:
                rows[k] = run_and_record(cfg, k, target_dir, config_yaml)
                progress.update()
                if on_episode:
                    on_episode(rows[k])
        else:
            pool = _pool(n_workers)
            futures = {pool.submit(run_and_record, cfg, k, target_dir, config_yaml): k for k in todo}
            for future in as_completed(futures):
                k = futures[future]
                rows[k] = future.result()
                progress.update()
                if on_episode:
                    on_episode(rows[k])
    except KeyboardInterrupt:
        shutdown_pool()  # cancel what has not started; every finished episode is already a complete file
        if job_dir is not None:
            info = {"status": "interrupted", "error": f"stopped after {len(rows)} of {cfg.episodes} episodes"}
            write_atomic(job_dir / "job.json", json.dumps(info, indent=1))
        raise
    finally:
        progress.close()
    ordered = [rows[k] for k in sorted(rows)]
    if job_dir is not None:
        _write_summary(job_dir, cfg, ordered, time.perf_counter() - start, len(todo))
    return ordered


def _label(cfg: Config) -> str:
    m = cfg.mode
    extra = f" {m.ratio:g}" if hasattr(m, "ratio") else ""
    if isinstance(m, LearnMode):
        extra = " coord" if m.coordination else " no-coord"
    return f"{cfg.scenario.name} {cfg.team.name} {cfg.scenario.n_robots}r {m.name}{extra}"


def _write_summary(job_dir: Path, cfg: Config, rows: list[dict], seconds: float, simulated: int) -> None:
    import csv
    import io

    buf = io.StringIO()
    names = list(dict.fromkeys(k for row in rows for k in row))
    writer = csv.DictWriter(buf, fieldnames=names)
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(job_dir / "summary.csv", buf.getvalue())
    info = {
        "status": "complete",
        "label": _label(cfg),
        "episodes": len(rows),
        "simulated": simulated,
        "seconds": round(seconds, 3),
        "config": asdict(cfg),
    }
    write_atomic(job_dir / "job.json", json.dumps(info, indent=1))


def format_table(rows: list[dict]) -> str:
    """A short table of the job's mean metrics (and learning outcome) for the terminal."""
    if not rows:
        return "no episodes"
    n = len(rows)
    lines = [f"{'metric':<18}{'mean':>10}{'min':>10}{'max':>10}"]
    for key in (*METRIC_NAMES, "weight_diff_level", "weight_diff"):
        vals = [r[key] for r in rows if r.get(key) is not None]
        if vals:
            lines.append(f"{key:<18}{sum(vals) / len(vals):>10.3f}{min(vals):>10.3f}{max(vals):>10.3f}")
    if rows[0].get("tracker") is not None:
        share = sum(1 for r in rows if r["tracker"] == 0) / n
        same = sum(1 for r in rows if r["weight_diff_level"] == 0) / n
        lines.append(f"{'robot 0 tracker':<18}{share:>10.3f}")
        lines.append(f"{'same weight (1,1)':<18}{same:>10.3f}")
    lines.append(f"({n} episodes)")
    return "\n".join(lines)
