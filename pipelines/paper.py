"""``python -m pipelines.paper [--out DIR] [--fresh] [overrides ...]``: the whole paper in one folder.

Runs the ``paper_simplest`` and ``paper_extended`` sweeps (Hydra multiruns into DIR/simplest and
DIR/extended), then the report into DIR/report. Rerunning resumes: complete episode logs of the same
configuration are kept and skipped (the sweep dirs are fixed, so the same jobs land in the same dirs);
``--fresh`` starts over, deleting only what museum wrote there. Extra arguments are Hydra overrides for
both sweeps, e.g. ``episodes=10 steps=5000`` or ``launcher=joblib``; with overrides or ``--fresh``, every
job's config is checked before anything is deleted or written. (Without either, nothing of the user's is at
stake: the shipped presets are checked by the test suite, and Hydra composes every job before the first
runs -- composing all 30 jobs once more would cost 3 s.) Ctrl-C or SIGTERM stops cleanly; every finished
episode is kept.

``--powered`` then decides every claim with a group-sequential design fixed before it starts
(``powered_runs``): it looks at the sweeps' episodes, then twice as many each look, up to ``--cap`` (30,
60, 120, 240, 480, 800 as shipped); at each look every job that a still undecided claim uses is raised to
the next look; each look's intervals are at 1 - 0.05 / looks (Bonferroni), and the report is written with
``--looks`` so that it says so. The claims left undecided at the last look are printed. The sweeps' logs
are full rate; the episodes the looks add are written with ``record=events`` (``EXTENSION_RECORD``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PRESETS = ("simplest", "extended")
MARKER = ".museum-paper"
"""file in DIR that says museum's paper pipeline made this folder (``--fresh`` deletes only in such)"""


class PipelineError(Exception):
    """The pipeline cannot start; the message names the value and what to do."""


def preset_jobs(
    experiment: str, overrides: list[str] | tuple[str, ...] = ()
) -> tuple[list[tuple[str, ...]], object]:
    """The overrides of every job of an experiment preset's sweep, and the composed preset config."""
    from hydra import compose, initialize_config_dir

    from museum.config import CONF_DIR, register_configs

    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", overrides=[f"experiment={experiment}", *overrides], return_hydra_config=True)
    params = cfg.hydra.sweeper.params or {}
    axes = [[f"{k}={v}" for v in str(vals).split(",")] for k, vals in params.items()]
    return list(itertools.product(*axes)), cfg


def check_overrides(overrides: list[str]) -> int:
    """Compose and validate every job of both presets; returns the planned episodes. Raises PipelineError.

    On more than one core the second preset is checked in a process of its own while this one checks the
    first: composing is Hydra's Python (about 0.15 s a job, 30 jobs), and the user waits for it."""
    from museum.jobs.pools import cpu_count
    from museum.run import override_problem

    problem = override_problem(overrides)  # a group given a non-name, an option whose extra is missing
    if problem is not None:
        raise PipelineError(problem)
    if cpu_count() < 2:
        results = [check_preset(preset, overrides) for preset in PRESETS]
    else:
        from museum.jobs.pools import process_pool, stop_now

        beside = process_pool(1, preload=("hydra.compose", "museum.config"))
        try:
            later = [beside.submit(check_preset, preset, list(overrides)) for preset in PRESETS[1:]]
            results = [check_preset(PRESETS[0], overrides), *(f.result() for f in later)]
        finally:
            stop_now(beside)  # and its forkserver: the report's workers start their own, with their preload
    for _, problem in results:  # the first preset's problem first, as checking them in turn would find
        if problem is not None:
            raise PipelineError(problem)
    return sum(total for total, _ in results)


def check_preset(preset: str, overrides: list[str]) -> tuple[int, str | None]:
    """Compose and validate every job of one preset: its planned episodes, or the problem's one line."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from museum.config import CONF_DIR, ConfigError, from_dict

    job: tuple[str, ...] = ()
    try:
        jobs, cfg = preset_jobs(f"paper_{preset}", overrides)
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
            for job in jobs:
                composed = compose("config", overrides=[f"experiment=paper_{preset}", *overrides, *job])
                from_dict(OmegaConf.to_container(composed, resolve=True))
    except ConfigError as err:
        return 0, f"{err} (paper_{preset}, job {' '.join(job)})"
    except Exception as err:  # Hydra's and OmegaConf's own errors name the override
        from museum.run import hydra_error_text

        text = " ".join(hydra_error_text(err, sep=": ").split()).split(" Config search path")[0]
        return 0, f"invalid override in {' '.join(overrides) or '(none)'}: {text}"
    return len(jobs) * int(cfg.episodes), None


def planned_episodes() -> int:
    """The episodes both presets plan, as they ship (one composition per preset)."""
    total = 0
    for preset in PRESETS:
        jobs, cfg = preset_jobs(f"paper_{preset}")
        total += len(jobs) * int(cfg.episodes)
    return total


# --- what museum wrote in DIR (so that --fresh deletes nothing else) ---------------------------------


def _entries(out: Path) -> list[Path]:
    """What ``out`` holds besides museum's bookkeeping (its lock and manifest)."""
    from museum.files.written import BOOKKEEPING

    return [p for p in sorted(out.iterdir()) if p.name not in BOOKKEEPING]


def refuse_fresh_unless_ours(out: Path) -> None:
    """Raise PipelineError, naming what, if ``--fresh`` may not empty ``out``: it is not a folder, or not one
    the pipeline made, or it holds anything that no manifest of museum's names (``museum.files.written``)."""
    from museum.files.folder_lock import LOCK_FILE
    from museum.files.written import unrecorded

    if not out.exists():
        return
    if not out.is_dir():
        raise PipelineError(f"--out {out} exists and is not a directory; give a folder for the results.")
    if not _entries(out):
        return
    if not (out / MARKER).is_file():
        raise PipelineError(
            f"--fresh refuses to empty {out}: it is not a folder made by pipelines.paper (no {MARKER} "
            "file) and holds other files; nothing was deleted. Give a new or empty --out folder."
        )
    foreign = unrecorded(out, keep=(out / LOCK_FILE, out / MARKER))
    if foreign:
        shown = ", ".join(str(p) for p in foreign[:5]) + (
            f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
        )
        raise PipelineError(
            f"--fresh refuses to empty {out}: it holds files museum did not write ({shown}); nothing was "
            "deleted. Move them elsewhere, or give another --out folder."
        )


def clear_for_fresh(out: Path) -> None:
    """Delete exactly what museum recorded writing in ``out``; refuse, deleting nothing, if it holds
    anything else."""
    from museum.files.folder_lock import LOCK_FILE
    from museum.files.written import remove_recorded

    refuse_fresh_unless_ours(out)  # again, right before deleting: the folder may have changed meanwhile
    if out.exists():
        remove_recorded(out, keep=(out / LOCK_FILE, out / MARKER))


def prepare_out(out: Path, fresh: bool) -> None:
    """Create (or check) the output folder and its marker. Raises PipelineError."""
    if out.exists() and not out.is_dir():
        raise PipelineError(f"--out {out} exists and is not a directory; give a folder for the results.")
    if fresh:
        clear_for_fresh(out)
    from museum.files.written import record, write_recorded

    new = not out.exists() or not _entries(out)
    out.mkdir(parents=True, exist_ok=True)
    if new or (out / MARKER).is_file():
        write_recorded(out / MARKER, json.dumps({"written_by": "museum pipelines.paper"}))
        record(out, *(f"{p}/" for p in (*PRESETS, "report")))
    elif not os.access(out, os.W_OK):
        raise OSError(13, "Permission denied", str(out))


def hydra_quote(value: str) -> str:
    """A value for a Hydra override, quoted so that commas, quotes and spaces in it stay literal."""
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


# --- running the sweeps -------------------------------------------------------------------------------


def _progress(out: Path, total: int | None, stop: threading.Event) -> None:
    """One bar for the whole pipeline (episode logs on disk / planned); log lines when not a terminal.
    ``total=None``: the shipped presets' count, composed here while the first sweep starts."""
    if total is None:
        try:
            total = planned_episodes()
        except Exception:  # the sweeps report a broken preset themselves; this bar just has no total
            total = 0
    count = lambda: sum(1 for _ in itertools.chain(*(out.glob(f"{p}/*/episodes/ep_*.mcap") for p in PRESETS)))  # noqa: E731
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=total or None, desc="paper", unit="ep", position=1)
        while not stop.wait(0.5):
            bar.n = min(count(), total or count())
            bar.refresh()
        bar.n = min(count(), total or count())
        bar.close()
        return
    last = -1
    while not stop.wait(10.0):
        done = count()
        if done != last:
            print(f"[paper] {done}/{total or '?'} episodes", flush=True)
            last = done


def _run(cmd: list[str]) -> int:
    """Run a sweep; SIGTERM or Ctrl-C here stops it the same way and waits for it to save its work.
    The child also stops by itself if this process dies (kill -9): see ``museum.run``."""
    from museum.run import PARENT_ENV

    proc = subprocess.Popen(cmd, env={**os.environ, PARENT_ENV: str(os.getpid())})
    try:
        return proc.wait()
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGTERM)
        proc.wait()
        raise


POWER_CAP = 800
"""--powered runs at most this many episodes of a job: its last look (docs/model.md, "How the powered protocol
was chosen": as shipped, no claim needs it and the protocol ends at 480, with 1.08 GB of logs)"""


def powered_sizes(out: Path, cap: int) -> tuple[int, ...]:
    """The looks of the powered protocol on ``out``'s sweeps: from the episodes their sweeps planned (the
    fewest, 30 as shipped; Hydra's multirun.yaml, which the powered runs leave as it was) to ``cap``
    (``analysis.claims.look_sizes``)."""
    import yaml

    from museum.analysis.claims import look_sizes

    planned = []
    for preset in PRESETS:
        try:
            planned.append(int(yaml.safe_load((out / preset / "multirun.yaml").read_text())["episodes"]))
        except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
            continue
    return look_sizes(min(min(planned, default=cap), cap), cap)


def powered_runs(out: Path, cap: int) -> int:
    """The powered protocol, a group-sequential design fixed before it starts: it looks at the sizes
    ``powered_sizes`` gives, each look's intervals at the corrected level (``analysis.claims.look_level``);
    at each look, every job an undecided claim uses is raised to the next look, and the protocol stops
    when every claim is decided or the last look is taken."""
    from museum.analysis.claims import look_level, powered_plan
    from museum.analysis.report import claim_rows

    sizes = powered_sizes(out, cap)
    print(f"[paper] --powered: looks at {', '.join(map(str, sizes))} episodes per cell, each interval at "
          f"{100 * look_level(len(sizes)):.2f}%", flush=True)  # fmt: skip
    for _ in sizes[1:]:
        df, _problems = claim_rows([out / p for p in PRESETS])  # the episodes the report decides on
        if df.empty:
            return 0
        plan, short = powered_plan(df, cap, sizes)
        if not plan:
            break
        for line in short:
            print(
                f"[paper] --powered: at the observed effect, the cap may leave undecided: {line}", flush=True
            )
        for job, episodes in sorted(plan.items()):
            print(f"[paper] --powered: {Path(job).name} to {episodes} episodes", flush=True)
            status = extend_job(Path(job), episodes)
            if status != 0:
                return status
    print(f"[paper] --powered: {undecided_line([out / p for p in PRESETS], len(sizes))}", flush=True)
    return 0


def undecided_line(dirs: list[Path], looks: int) -> str:
    """Which claims the stored logs of ``dirs`` leave undecided, after the powered runs."""
    from museum.analysis.claims import UNDECIDED, evaluate_claims
    from museum.analysis.report import claim_rows

    df, _ = claim_rows(dirs)
    left = [
        claim.id for claim, result in evaluate_claims(df, looks) if result and result.verdict == UNDECIDED
    ]
    return f"still undecided: {', '.join(left)}" if left else "every claim with data is decided"


def job_overrides(job: Path) -> list[str]:
    """The overrides a sweep job ran with (the sweep's and the user's), from its ``.hydra`` folder."""
    import yaml

    return yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text()) or []


EXTENSION_RECORD = "events"
"""the record preset of the episodes a job is extended by: they feed the claims, which read the summary and
events only, so without the full-rate state (3-12% of the bytes); the job's first episodes keep theirs"""


def extend_job(job: Path, episodes: int, record: str = EXTENSION_RECORD) -> int:
    """Run job ``job`` again at ``episodes`` episodes, in its own dir: the finished episodes are kept (resume)
    and the new ones added, their logs written with ``record`` (a conf/record preset). Returns the exit
    status."""
    # the job's own overrides, but its record preset (the log's form, not its results; a record.FIELD= of
    # the job's stays, as it may fix the log's layout); a later episodes= wins
    own = [o for o in job_overrides(job) if o.lstrip("+~").split("=", 1)[0] != "record"]
    cmd = [sys.executable, "-m", "museum.run", *own, f"record={record}", f"episodes={episodes}",
           f"hydra.run.dir={hydra_quote(str(job))}"]  # fmt: skip
    return _run(cmd)


def sweep_command(preset: str, out: Path, overrides: list[str]) -> list[str]:
    """The ``museum.run`` multirun of one paper preset into ``out / preset``."""
    return [sys.executable, "-m", "museum.run", "-m", f"experiment=paper_{preset}",
            f"hydra.sweep.dir={hydra_quote(str(out / preset))}", *overrides]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Reproduce the paper: both sweeps, then the report.")
    ap.add_argument("--out", type=Path, default=Path("outputs/paper"), help="folder for everything")
    ap.add_argument("--fresh", action="store_true", help="delete museum's earlier results in DIR first")
    ap.add_argument("--powered", action="store_true", help="then more episodes of the jobs of undecided claims, "
                    "look by look (30, 60, ... --cap per cell), until every claim is decided")  # fmt: skip
    ap.add_argument("--cap", type=int, default=POWER_CAP, help="--powered: episodes per job at most")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for both sweeps")
    args = ap.parse_args(argv)
    from museum.files.procs import stop_on_sigterm

    stop_on_sigterm()
    if args.cap < 1:
        print(f"pipelines.paper: --cap {args.cap} is not allowed; give the most episodes per job "
              f"--powered may run, a whole number of at least 1 (default {POWER_CAP}).", file=sys.stderr)  # fmt: skip
        return 2
    from museum.files.folder_lock import FolderBusy, FolderLock

    if args.out.exists() and not args.out.is_dir():
        print(f"pipelines.paper: --out {args.out} exists and is not a directory; give a folder for the "
              "results.", file=sys.stderr)  # fmt: skip
        return 2
    try:
        lock = FolderLock(args.out, "pipelines.paper").acquire()
    except (FolderBusy, OSError) as err:
        return refused(err)
    try:
        return _main(args)
    except KeyboardInterrupt:  # a stop outside the sweeps (composing, the report): the same one line
        print(
            "[paper] stopped; finished episodes are kept, rerun the same command to resume", file=sys.stderr
        )
        return 130
    finally:
        lock.release()


def refused(err: Exception) -> int:
    """One line for why the pipeline cannot start, and its exit status: 2 for the user's arguments, 1 for a
    folder that is busy or cannot be written."""
    from museum.files.atomic import os_error_text

    if isinstance(err, OSError):
        print(f"pipelines.paper: {os_error_text(err)}; give a writable --out folder.", file=sys.stderr)
        return 1
    print(f"pipelines.paper: {err}", file=sys.stderr)
    return 2 if isinstance(err, PipelineError) else 1


def _main(args: argparse.Namespace) -> int:
    from museum.files.procs import stop_on_sigterm

    stages = {}
    start = time.perf_counter()
    try:
        if args.fresh:
            refuse_fresh_unless_ours(args.out)  # at once, not after composing every job (0.2 s each)
        if args.overrides or args.fresh:
            total = check_overrides(args.overrides)  # before anything is deleted or written
            stages["checking every job's config"] = time.perf_counter() - start
        else:
            total = None  # the progress thread counts them: composing takes 0.4 s, and the sweep can start
        prepare_out(args.out, args.fresh)
    except (PipelineError, OSError) as err:
        return refused(err)
    stop_on_sigterm()
    stop = threading.Event()
    watcher = threading.Thread(target=_progress, args=(args.out, total, stop), daemon=True)
    watcher.start()
    prefetch = None
    try:
        for preset in PRESETS:
            cmd = sweep_command(preset, args.out, args.overrides)
            print(f"[paper] {' '.join(cmd[2:])}", flush=True)
            began = time.perf_counter()
            if preset != PRESETS[0] and prefetch is None:
                # this process only waits for the sweep: meanwhile it prepares the report on the finished
                # sweeps (imports, their rows, the report's workers) in the gaps the sweep leaves on a core
                prefetch = threading.Thread(target=_prepare_report, args=(args.out, PRESETS[:1]), daemon=True)
                prefetch.start()
            status = _run(cmd)
            stages[f"the {preset} sweep"] = time.perf_counter() - began
            if status != 0:
                print(f"[paper] the {preset} sweep did not finish whole (exit {status}); see its sweep.json",
                      file=sys.stderr)  # fmt: skip
                return status
        if args.powered:
            status = powered_runs(args.out, args.cap)
            if status != 0:
                return status
    except KeyboardInterrupt:
        print(
            "[paper] stopped; finished episodes are kept, rerun the same command to resume", file=sys.stderr
        )
        return 130
    finally:
        stop.set()
        watcher.join()
    began = time.perf_counter()
    if prefetch is not None:
        prefetch.join()
    from museum.analysis.report import main as report

    looks = ["--looks", str(len(powered_sizes(args.out, args.cap)))] if args.powered else []
    status = report([str(args.out / p) for p in PRESETS] + ["--out", str(args.out / "report"), *looks])
    stages["the report"] = time.perf_counter() - began
    size = sum(p.stat().st_size for p in args.out.rglob("*") if p.is_file() and not p.is_symlink())
    print(f"[paper] done in {time.perf_counter() - start:.1f} s, {size / 1e9:.2f} GB in {args.out}: "
          f"{args.out / 'report' / 'report.html'}")  # fmt: skip
    print(f"[paper] {breakdown(args.out, stages)}")
    return status


def _prepare_report(out: Path, presets: tuple[str, ...]) -> None:
    """``analysis.report.prepare`` on the finished sweeps; a failure here only means the report does
    that work itself."""
    try:
        from museum.analysis.report import prepare

        prepare([out / p for p in presets])
    except Exception:
        pass


def breakdown(out: Path, stages: dict[str, float]) -> str:
    """Where the wall time went: each stage, and the episodes' simulation and logging time in the
    sweeps' workers (summed over workers, from each job's summary.csv; kept episodes count nothing)."""
    import csv

    work = {"seconds": 0.0, "log_seconds": 0.0}
    for summary in itertools.chain(*(out.glob(f"{p}/*/summary.csv") for p in PRESETS)):
        with open(summary, newline="") as f:
            for row in csv.DictReader(f):
                for key in work:
                    try:
                        work[key] += float(row.get(key) or 0.0)
                    except ValueError:
                        pass
    parts = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in stages.items())
    return (f"wall time: {parts}; in the sweeps' workers: simulation {work['seconds']:.1f} s, logging "
            f"{work['log_seconds']:.1f} s (summed over workers)")  # fmt: skip


def cli() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    cli()
