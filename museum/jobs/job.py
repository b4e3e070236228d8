"""One job: every episode of one configuration, in parallel worker processes, each written to its log.

``run_job`` is the plain function behind ``python -m museum.run``; tests call it directly. A job dir holds
``episodes/ep_<k>.mcap`` (one per episode, written atomically), ``summary.csv`` (one row per episode) and
``job.json`` (config, status, timings). Complete episode logs already in the dir are kept and skipped --
only when they were written by this same configuration (``museum.config.identity``); a log of another
configuration stops the job before anything is run or written (docs/reliability.md).
"""

from __future__ import annotations

import json
import logging
import os
import signal
import sys
import time
from collections.abc import Callable
from concurrent.futures import Executor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

from museum.config import (
    OUTSIDE_MODES,
    Config,
    ConfigError,
    LearnMode,
    PolicyMode,
    dotted_columns,
    identity,
    identity_diff,
    identity_hash,
    validate,
)
from museum.files.atomic import os_error_text, remove_stale_temp_files
from museum.files.folder_lock import FolderBusy, FolderLock
from museum.files.layout import EPISODE_FILE, EPISODES, episode_path
from museum.files.procs import stop_on_sigterm
from museum.files.written import record, write_recorded
from museum.model.episode import EpisodeResult, episode_row, memory_estimate, run_episode
from museum.model.metrics import METRIC_NAMES
from museum.model.provenance import UNKNOWN_CODE, code_version, provenance

log = logging.getLogger("museum")

_POOL: tuple[int, Executor] | None = None
POOL_RESTARTS = 2
"""times a job replaces a pool whose worker died (killed by the OS) before it gives up"""


class JobError(Exception):
    """A job cannot start or go on; the message says why and what to do (shown without a traceback)."""


def worker_count(cfg: Config) -> int:
    """Worker processes for a job: cfg.workers, or one per core; never more than the episodes."""
    from museum.jobs.pools import cpu_count

    cores = cpu_count()
    return max(1, min(cfg.workers or cores, cfg.episodes))


# --- worker processes -------------------------------------------------------------------------------

_IN_EPISODE = False
_STOPPING = False
_IS_WORKER = False


def _stop_episode(signum, frame) -> None:
    """SIGTERM in a worker -- the job stopping its pool, or CPython ending a pool that broke: an idle worker
    exits at once; a running episode is abandoned at its next chunk boundary (its temp file is removed) and
    the worker exits then, taking no more work. (An idle worker that stayed would be left blocked for good
    on the call queue's lock if a killed peer held it, and the pool's manager thread, joining it, would
    block the next job's submit on Python 3.12+ and the process's exit on all.)"""
    global _STOPPING
    first = not _STOPPING
    _STOPPING = True
    if not _IN_EPISODE:
        os._exit(0)
    if first:
        raise KeyboardInterrupt(f"signal {signum}")


def _worker_init() -> None:
    global _IS_WORKER
    _IS_WORKER = True
    signal.signal(signal.SIGTERM, _stop_episode)


def _pool(n: int) -> Executor:
    """A process pool kept for the life of the process, so a sweep of many jobs starts workers once."""
    global _POOL
    if _POOL is None or _POOL[0] != n:
        if _POOL is not None:
            _POOL[1].shutdown(cancel_futures=True)
        from museum.jobs.pools import process_pool

        # workers start from a forkserver that holds the compiled kernel already (museum.jobs.pools)
        _POOL = (
            n,
            process_pool(n, preload=("museum.jobs.warm",), initializer=_worker_init),
        )
    return _POOL[1]


def start_pool_in_background(n: int) -> None:
    """Make the pool of ``n`` workers now and start its processes from a thread: the forkserver loads
    the compiled kernel (``museum.jobs.warm``, about a second) while the caller goes on -- a sweep composes its
    jobs meanwhile. A pool of 1 is never made (``_run_episodes`` runs one worker in-process)."""
    if n < 2:
        return
    from museum.jobs.pools import start_workers_in_background

    start_workers_in_background(_pool(n), n)


def shutdown_pool() -> None:
    """Stop the worker processes once their running episodes end (cancelling those not yet started)."""
    global _POOL
    if _POOL is not None:
        _POOL[1].shutdown(wait=True, cancel_futures=True)
        _POOL = None


def stop_pool() -> None:
    """Stop the worker processes now: running episodes are abandoned between two chunks (within a fraction
    of a second), their temp files removed; finished episode logs are complete files already."""
    global _POOL
    if _POOL is None:
        return
    pool = _POOL[1]
    _POOL = None
    from museum.jobs.pools import stop_now

    stop_now(pool)  # each worker abandons its episode and removes its temp file first


def simulate(cfg: Config, k: int, record: bool = False) -> EpisodeResult:
    """Episode ``k`` of ``cfg`` by its controller: a mode of the compiled kernel, or an outside policy through
    the environment (mode=policy); ``record`` keeps the full-rate trace."""
    if isinstance(cfg.mode, PolicyMode):
        from museum.jobs.policy import run_policy_episode

        return run_policy_episode(cfg, k, record)
    return run_episode(cfg, k, record=record)


def run_and_record(cfg: Config, k: int, job_dir: str | None, config_yaml: str | None) -> dict:
    """Worker body: simulate episode k and write its log (when recording); returns its row."""
    global _IN_EPISODE
    if _STOPPING:
        raise KeyboardInterrupt("the job is stopping")
    _IN_EPISODE = True
    try:
        recording = job_dir is not None and cfg.record.format != "none"
        result = simulate(cfg, k, record=recording)
        logging_start = time.perf_counter()
        ident = identity(cfg)  # once per episode: the row, the log's row and its summary all use it
        row = episode_row(cfg, result, ident)
        if recording:
            from museum.logs.writer import write_episode

            path = episode_path(Path(job_dir), k)
            write_episode(path, cfg, result, config_yaml=config_yaml, row=row, ident=ident)
            record(path.parent, path.name)
            if cfg.record.format == "mcap_rerun":
                # the recording is a view of the log just written, so it can never disagree with it
                from museum.logs.reader import read_episode
                from museum.logs.rerun_view import save_rrd

                save_rrd(read_episode(path), path.with_suffix(".rrd"))
                record(path.parent, path.with_suffix(".rrd").name)
        row["log_seconds"] = time.perf_counter() - logging_start  # wall time, like "seconds": not in the log
        return row
    finally:
        _IN_EPISODE = False
        if _STOPPING and _IS_WORKER:
            os._exit(0)  # stopped mid-episode: what it wrote is cleaned up by now; take no more work


# --- what is already in the job dir -----------------------------------------------------------------


def _episode_logs(job_dir: Path) -> dict[int, Path]:
    """Every ``episodes/ep_<k>.mcap`` entry by k; an entry that is not a file stops the job."""
    folder = job_dir / EPISODES
    if not folder.is_dir():
        return {}
    found = {}
    for path in sorted(folder.iterdir()):
        m = EPISODE_FILE.match(path.name)
        if not m:
            continue
        if not path.is_file():
            what = "a broken link" if path.is_symlink() and not path.exists() else "not a regular file"
            raise JobError(
                f"{path} is {what}, where episode {int(m[1])}'s log belongs; move it out of the job dir "
                "(museum deletes nothing it did not write) and rerun."
            )
        found[int(m[1])] = path
    return found


def _read_identity(path: Path) -> tuple[dict | None, dict | None]:
    """(summary, identity) of a complete museum log, (None, None) for an incomplete, damaged (a chunk's
    bytes fail the data CRC) or foreign file."""
    from museum.logs.reader import LogError, data_intact, read_summary

    try:
        summary = read_summary(path)
    except LogError:
        return None, None
    if data_intact(path) is False:
        log.warning(
            f"{path}: its data fails its CRC (damaged after it was written); it is not kept as complete"
        )
        return None, None
    ident = summary.get("identity")
    return summary, ident if isinstance(ident, dict) else {}


def _same_config(summary: dict, ident: dict, k: int, want_hash: str) -> bool:
    """A complete log is episode k of the configuration whose identity hash is ``want_hash``."""
    return bool(ident) and identity_hash(ident) == want_hash and summary.get("episode") == k


def _log_code(summary: dict) -> str:
    """The code version a complete log was written by (``museum.model.provenance``)."""
    code = summary.get("code")
    return code if isinstance(code, str) and code else UNKNOWN_CODE


def _check_ours(path: Path) -> None:
    """An unreadable ``ep_<k>.mcap`` may be rewritten only if museum wrote it (its MCAP header says so):
    museum's writes are atomic, so anything else is someone else's file."""
    from museum.logs.reader import log_profile

    if log_profile(path) != "museum":
        raise JobError(
            f"{path} is not a museum episode log (not an MCAP file of profile 'museum'); museum deletes "
            "nothing it did not write: move it out of the job dir and rerun."
        )


def existing_rows(cfg: Config, job_dir: Path) -> dict[int, dict]:
    """Rows of the complete logs of this configuration for episodes 0..episodes-1.

    With ``resume``, a complete log of another configuration raises JobError naming the fields that differ.
    With ``resume=false`` nothing is kept, and complete museum logs of other episodes (k >= episodes) are
    removed, so the job dir ends up holding exactly this run's episodes."""
    want = identity(cfg)
    want_hash = identity_hash(want)
    code = code_version()
    rows: dict[int, dict] = {}
    mismatched: list[tuple[int, str]] = []
    other_code: dict[str, list[int]] = {}
    for k, path in _episode_logs(job_dir).items():
        summary, ident = _read_identity(path)
        if summary is None:
            _check_ours(path)
            continue  # a damaged museum log: rewritten if it is one of this run's episodes
        if not cfg.resume:
            if k >= cfg.episodes:
                path.unlink()
                path.with_suffix(".rrd").unlink(missing_ok=True)
            continue
        if k >= cfg.episodes:
            continue  # not counted; kept
        if not _same_config(summary, ident, k, want_hash):
            why = identity_diff(ident, want) if ident else "the log has no configuration record"
            mismatched.append((k, why))
        elif _log_code(summary) != code:
            other_code.setdefault(_log_code(summary), []).append(k)
        elif cfg.record.format != "mcap_rerun" or path.with_suffix(".rrd").is_file():
            rows[k] = summary["row"]
    if mismatched:
        first_k, why = mismatched[0]
        raise JobError(
            f"{job_dir} holds {len(mismatched)} episode log(s) of another configuration "
            f"(ep_{first_k:03d}.mcap: {why}); nothing was run or written. Results are kept only for the "
            "configuration that made them: run into a new dir (hydra.run.dir=... or hydra.sweep.dir=...), "
            "or pass resume=false to redo this dir's episodes with the new configuration."
        )
    if other_code:
        found = "; ".join(
            f"{len(ks)} of code {c} (ep_{ks[0]:03d}.mcap{' ...' if len(ks) > 1 else ''})"
            for c, ks in sorted(other_code.items())
        )
        raise JobError(
            f"{job_dir} holds episode logs of this configuration made by other code: {found}; this code is "
            f"{code} (the version and a digest of the model's sources, museum.model.provenance). Nothing was run "
            "or written: episodes of two codes are not one job. Run into a new dir (hydra.run.dir=... or "
            "hydra.sweep.dir=...), or pass resume=false to redo this dir's episodes with this code."
        )
    return rows


def complete_on_disk(cfg: Config, job_dir: Path) -> int:
    """How many of episodes 0..episodes-1 have a complete log of this configuration in the job dir."""
    want, code = identity_hash(identity(cfg)), code_version()
    n = 0
    for k, path in _episode_logs(job_dir).items():
        summary, ident = _read_identity(path)
        if (
            k < cfg.episodes
            and summary is not None
            and _same_config(summary, ident, k, want)
            and _log_code(summary) == code
        ):
            n += 1
    return n


def available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable), or the physical memory."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _gib(n: float) -> str:
    return f"{n / 2**30:,.1f} GiB" if n >= 2**30 else f"{n / 2**20:,.1f} MiB"


WORKER_MEMORY = 64 * 2**20
"""memory of one worker process beside its episode's data (the interpreter, numpy, numba and the loaded
kernel, less what it shares with the server it was forked from)"""


WORKERS_PER_CORE = 4
"""at most this many worker processes per core: a job is bound by the processor, so more only share the
same cores, each with its own memory (the memory check counts that too)"""


def check_workers(cfg: Config) -> None:
    """Refuse far more worker processes than the cores this process may use."""
    from museum.jobs.pools import cpu_count

    most = WORKERS_PER_CORE * cpu_count()
    if cfg.workers > most:
        raise ConfigError(
            f"workers={cfg.workers} is more than {most} ({WORKERS_PER_CORE} per core of the {cpu_count()} this "
            f"process may use), which would only slow the job; give workers from 1 to {most}, or 0 for one "
            "per core."
        )


def check_memory(cfg: Config, n_workers: int, recording: bool) -> None:
    """Refuse, before allocating anything, a job whose episodes cannot fit in memory."""
    one = memory_estimate(cfg, recording) + WORKER_MEMORY
    need = one * n_workers
    limit = available_memory()
    if need > limit:
        raise ConfigError(
            f"this job needs about {_gib(need)} of memory ({_gib(one)} per worker x {n_workers} worker(s)), "
            f"more than the {_gib(limit)} available (steps={cfg.steps}, scenario.n_robots={cfg.scenario.n_robots}, "
            f"record={cfg.record.format}); use fewer steps or robots, record=none, or workers=1."
        )


def disk_estimate(cfg: Config) -> int:
    """At most about how many bytes one episode's log takes: its full-rate state and poses as stored,
    before compression (zstd keeps about half), plus the light channels."""
    from museum.model.metrics import mask_words

    s, r = cfg.scenario, cfg.record
    if r.format == "none":
        return 0
    per_step = 8 * s.n_robots + 8 * s.n_targets + 4 * s.n_robots * mask_words(s.n_targets) + 5 * s.n_robots
    poses = (cfg.steps // r.pose_every + 1) * (33 * (s.n_robots + s.n_targets) + 40)
    rrd = 2 if r.format == "mcap_rerun" else 1
    return rrd * (per_step * cfg.steps + poses) + 64 * 1024


def check_disk(cfg: Config, job_dir: Path, episodes: int) -> None:
    """Refuse a job whose logs would not fit on the disk of ``job_dir``, naming the estimate and the space."""
    import shutil

    need = disk_estimate(cfg) * episodes
    if not need:
        return
    folder = job_dir
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if need > free:
        raise JobError(
            f"the logs of this job's {episodes:,} episodes would take up to about {_gib(need)} "
            f"({_gib(disk_estimate(cfg))} each at steps={cfg.steps}, scenario.n_robots={cfg.scenario.n_robots}, "
            f"record={cfg.record.format}), more than the {_gib(free)} free on the disk of {job_dir}; use fewer "
            "episodes or steps, record=none, or a dir on a larger disk; nothing was run or written."
        )


# --- progress and signals ---------------------------------------------------------------------------


class Progress:
    """A tqdm bar on a terminal; plain log lines (about every 10%) otherwise."""

    def __init__(self, total: int, label: str, enabled: bool = True, unit: str = "episodes"):
        self.total, self.label, self.done, self.unit = total, label, 0, unit
        self.per = "ep" if unit == "episodes" else unit  # the rate's unit
        self.start = time.perf_counter()
        self.bar = None
        self.next_line = 0.1
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit=self.per, leave=False)

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.total and self.done / self.total >= self.next_line:
            rate = self.done / max(time.perf_counter() - self.start, 1e-9)
            eta = (self.total - self.done) / rate if rate else 0.0
            log.info(
                f"{self.label}: {self.done}/{self.total} {self.unit}, {rate:.1f} {self.per}/s, ETA {eta:.0f} s"
            )
            while self.next_line <= self.done / self.total:
                self.next_line += 0.1

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# --- the job ----------------------------------------------------------------------------------------


def _prepare(job_dir: Path) -> None:
    """Make the job dir's episodes folder, and remove what killed writers left (their temp files)."""
    (job_dir / EPISODES).mkdir(parents=True, exist_ok=True)
    record(job_dir, f"{EPISODES}/")
    remove_stale_temp_files(job_dir / EPISODES)
    remove_stale_temp_files(job_dir)


def run_job(
    cfg: Config,
    job_dir: Path | None,
    config_yaml: str | None = None,
    on_episode: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run every episode of ``cfg`` (resuming from complete logs in ``job_dir``); returns rows by episode.

    ``job_dir=None`` runs without writing anything. ``config_yaml`` is the resolved config to store in
    each log (defaults to the dataclass as YAML). Raises ConfigError for a bad config, JobError when the
    job dir or the machine cannot take the job, KeyboardInterrupt on Ctrl-C or SIGTERM.
    """
    return start_job(cfg, job_dir, config_yaml, on_episode).finish()


def start_job(
    cfg: Config,
    job_dir: Path | None,
    config_yaml: str | None = None,
    on_episode: Callable[[dict], None] | None = None,
) -> RunningJob:
    """``run_job`` up to its episodes: checks the config and the job dir, then queues the episodes in the
    worker pool and returns without waiting for them (``RunningJob.finish`` does). A sweep starts the
    next job while this one's episodes run. Raises as ``run_job`` does."""
    validate(cfg)  # a Config changed after it was built is checked again
    if cfg.mode.name in OUTSIDE_MODES:
        from museum.jobs.policy import check_policy

        check_policy(cfg)  # a factory that does not import: before any episode runs
    started = time.perf_counter()
    recording = job_dir is not None and cfg.record.format != "none"
    check_workers(cfg)
    n_workers = worker_count(cfg)
    check_memory(cfg, n_workers, recording)
    rows: dict[int, dict] = {}
    lock = None
    try:
        if job_dir is not None:
            job_dir = Path(job_dir)
            if job_dir.exists() and not job_dir.is_dir():
                raise JobError(
                    f"{job_dir} exists and is not a directory; give a run or sweep dir that is one."
                )
            lock = FolderLock(job_dir, "museum.run").acquire()  # one writer per job dir, until finish()
            rows = existing_rows(cfg, job_dir)
            if recording:
                check_disk(cfg, job_dir, cfg.episodes - len(rows))
            _prepare(job_dir)
            if config_yaml is None:
                from omegaconf import OmegaConf

                config_yaml = OmegaConf.to_yaml(OmegaConf.create(asdict(cfg)))
        stop_on_sigterm()
        job = RunningJob(cfg, job_dir, config_yaml, rows, n_workers, on_episode, started, lock)
        job.submit()
        return job
    except FolderBusy as err:
        raise JobError(str(err)) from None
    except KeyboardInterrupt:
        stop_pool()  # a Ctrl-C while the workers start (see museum.jobs.pools.end_forkserver)
        if lock is not None:
            lock.release()
        raise
    except OSError as err:
        stop_pool()
        if lock is not None:
            lock.release()
        raise _disk_error(err) from err
    except BaseException:
        if lock is not None:
            lock.release()
        raise


def _disk_error(err: OSError) -> JobError:
    """A job's environment fault (full or read-only disk) as the one message a user sees."""
    return JobError(f"{os_error_text(err)}; complete episode logs already written are kept, rerun to resume.")


class RunningJob:
    """A job whose episodes are queued (``start_job``): ``finish`` collects them and writes the summary,
    ``abandon`` records that the job was stopped."""

    def __init__(
        self,
        cfg: Config,
        job_dir: Path | None,
        config_yaml: str | None,
        rows: dict[int, dict],
        n_workers: int,
        on_episode: Callable[[dict], None] | None,
        started: float,
        lock: FolderLock | None = None,
    ):
        self.cfg, self.job_dir, self.config_yaml, self.rows = cfg, job_dir, config_yaml, rows
        self.lock = lock
        """the job dir's lock, held from ``start_job`` until the job is finished or abandoned"""
        self.n_workers, self.on_episode, self.started = n_workers, on_episode, started
        self.started_at = time.time() - (time.perf_counter() - started)
        """when the job started, as wall-clock time (job.json)"""
        self.todo = [k for k in range(cfg.episodes) if k not in rows]
        self.target_dir = str(job_dir) if job_dir is not None else None
        """where the workers write the logs (None: no logs)"""
        self.in_pool = n_workers > 1 and len(self.todo) > 1
        """the episodes run in the worker pool (else in this process, one after another, in ``finish``)"""
        self.futures: dict = {}
        self.pool: Executor | None = None

    def submit(self) -> None:
        """Queue the episodes not yet done in the worker pool (a job of one worker waits for ``finish``).
        A pool broken already (a worker of the job before was killed) is left to ``finish``, which
        replaces it."""
        if not self.in_pool:
            return
        try:
            self._queue()
        except BrokenProcessPool:
            pass  # what was queued before the break is kept; ``finish`` replaces the pool for the rest

    def _queue(self) -> None:
        self.pool = _pool(self.n_workers)
        pending = [k for k in self.todo if k not in self.rows]
        self.futures = {}
        for k in pending:
            self.futures[self.pool.submit(run_and_record, self.cfg, k, self.target_dir, self.config_yaml)] = k

    def finish(self) -> list[dict]:
        """Wait for the episodes, write summary.csv and job.json; returns the rows by episode. Raises
        JobError, KeyboardInterrupt (after recording the stop in job.json) as ``run_job`` does."""
        try:
            return self._finish()
        finally:
            if self.lock is not None:
                self.lock.release()

    def _finish(self) -> list[dict]:
        progress = Progress(len(self.todo), _label(self.cfg), self.cfg.progress)
        try:
            try:
                self._collect(progress)
            except KeyboardInterrupt:
                stop_pool()  # abandon running episodes now; every finished one is already a complete file
                self.abandon()
                raise
            finally:
                progress.close()
            ordered = [self.rows[k] for k in sorted(self.rows)]
            if self.job_dir is not None:
                seconds = time.perf_counter() - self.started
                _write_summary(self.job_dir, self.cfg, ordered, seconds, len(self.todo), self.started_at)
            return ordered
        except OSError as err:
            stop_pool()
            raise _disk_error(err) from err

    def abandon(self) -> None:
        """Record in job.json that the job stopped, and how many of its episode logs are complete (the
        caller has stopped the pool)."""
        if self.job_dir is None:
            return
        try:
            done = complete_on_disk(self.cfg, self.job_dir)
            info = job_info(self.cfg, "interrupted", self.started_at, complete=done, episodes=self.cfg.episodes,
                            error=f"stopped with {done} of {self.cfg.episodes} episode logs complete")  # fmt: skip
            write_recorded(self.job_dir / "job.json", json.dumps(info, indent=1))
        finally:
            if self.lock is not None:
                self.lock.release()

    def _done(self, k: int, row: dict, progress: Progress) -> None:
        self.rows[k] = row
        progress.update()
        if self.on_episode:
            self.on_episode(row)

    def _collect(self, progress: Progress) -> None:
        if not self.in_pool:
            for k in self.todo:
                self._done(k, run_and_record(self.cfg, k, self.target_dir, self.config_yaml), progress)
            return
        global _POOL
        for _attempt in range(POOL_RESTARTS + 1):
            try:
                if not self.futures:
                    self._queue()
                for future in as_completed(self.futures):
                    self._done(self.futures[future], future.result(), progress)
                return
            except BrokenProcessPool:
                # a worker died (kill -9, the OOM killer): keep what finished, replace the pool, redo the rest
                from museum.jobs.pools import end_workers, pool_workers

                end_workers(pool_workers(self.pool))
                if _POOL is not None and _POOL[1] is self.pool:
                    _POOL = None  # (a job queued after this one may have replaced it already)
                for future, k in self.futures.items():
                    if (
                        k not in self.rows
                        and future.done()
                        and not future.cancelled()
                        and future.exception() is None
                    ):
                        self._done(k, future.result(), progress)
                self.futures = {}
                log.warning(
                    f"{_label(self.cfg)}: a worker process died; restarting the pool and redoing "
                    f"{sum(1 for k in self.todo if k not in self.rows)} episodes"
                )
        raise JobError(
            f"worker processes died {POOL_RESTARTS + 1} times (killed by the OS, e.g. out of memory?); "
            f"{len(self.rows)} of {self.cfg.episodes} episodes are complete and kept, rerun to resume."
        )


def _label(cfg: Config) -> str:
    m = cfg.mode
    extra = f" {m.ratio:g}" if hasattr(m, "ratio") else ""
    if isinstance(m, LearnMode):
        extra = " coord" if m.coordination else " no-coord"
    return f"{cfg.scenario.name} {cfg.team.name} {cfg.scenario.n_robots}r {m.name}{extra}"


def _write_summary(
    job_dir: Path, cfg: Config, rows: list[dict], seconds: float, simulated: int, started: float
) -> None:
    import csv
    import io

    buf = io.StringIO()
    names = list(dict.fromkeys(k for row in rows for k in row))
    writer = csv.writer(buf)
    dotted = dotted_columns(names)
    writer.writerow([dotted.get(n, n) for n in names])  # config fields by their dotted names
    writer.writerows([row.get(n, "") for n in names] for row in rows)
    write_recorded(job_dir / "summary.csv", buf.getvalue())
    info = job_info(
        cfg, "complete", started, episodes=len(rows), simulated=simulated, seconds=round(seconds, 3)
    )
    write_recorded(job_dir / "job.json", json.dumps(info, indent=1))


def _utc(t: float) -> str:
    from datetime import UTC, datetime

    return datetime.fromtimestamp(t, UTC).isoformat(timespec="seconds")


def job_info(cfg: Config, status: str, started: float, **facts) -> dict:
    """What job.json says of a job (the run catalog reads it): its status and ``facts``, when it started
    and ended (UTC), the configuration with its identity hash, and the code that ran it."""
    return {
        "status": status,
        "label": _label(cfg),
        **facts,
        "planned": cfg.episodes,
        "started": _utc(started),
        "finished": _utc(time.time()),
        "config_hash": identity_hash(identity(cfg)),
        **provenance(),
        "config": asdict(cfg),
    }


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
