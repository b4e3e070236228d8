"""``python -m museum.run``: run the episodes of one configuration (or, with -m, a sweep of them).

The Hydra entry point is thin: it turns the composed config into a validated ``Config`` and calls
``museum.jobs.job.run_job``, the plain function the tests call. A user's mistake or an environment fault is
one paragraph on stderr and exit status 2 (bad config) or 1 (the job could not run), never a traceback.

In a sweep on the local launcher, a job returns once its episodes are queued in the worker pool and the
next job finishes it (waits for its episodes, writes its summary, prints its table) after queueing its
own: Hydra's composing of each job (about 0.1 s) then overlaps the episodes instead of idling the
workers. Ctrl-C or SIGTERM records the stop in both jobs' job.json.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from museum.config import CONF_DIR, ConfigError, from_dict, register_configs

log = logging.getLogger("museum")

PARENT_ENV = "MUSEUM_PARENT_PID"
"""set by a pipeline that starts this run: the run stops (as on SIGTERM) once that process is gone"""
FAILURES = ".museum_failures"
"""folder of a sweep dir holding one JSON record per failed job (the job's own dir is left as it was)"""


def failure_path(job_dir: Path) -> Path:
    """Where a sweep records that the job in ``job_dir`` failed."""
    return job_dir.parent / FAILURES / f"{job_dir.name}.json"


_RUNNING: list = []
"""the job whose episodes are in the worker pool, not yet finished: ``(RunningJob, job_dir, multirun)``"""
PIPELINE = False
"""set by ``museum.jobs.callbacks.SweepReport`` for a sweep on the local launcher (it finishes the last job): a
job then returns once its episodes are queued, and the next job finishes it after queueing its own, so
the workers run episodes while Hydra composes the next job"""


def run_from_hydra(cfg: DictConfig) -> list[dict] | None:
    """Validate, run the job into Hydra's output dir, print its table (in a sweep on the local launcher:
    queue its episodes, then finish the job before it). Errors: see the module doc."""
    from hydra.core.hydra_config import HydraConfig

    from museum.jobs.job import JobError, start_job, worker_count

    hc = HydraConfig.get()
    job_dir = Path(hc.runtime.output_dir)
    multirun = hc.mode is not None and hc.mode.name == "MULTIRUN"
    if multirun:
        failure_path(job_dir).unlink(missing_ok=True)
    job = config = None
    _record_hydra_files(job_dir, multirun)
    try:
        config = from_dict(OmegaConf.to_container(cfg, resolve=True))
        _check_tracker(config)  # an unreachable tracker or a missing extra: before any episode runs
        if _RUNNING and _RUNNING[0][0].n_workers != worker_count(config):
            finish_running_job()  # its pool is not this job's size: finish it before the pool is replaced
        job = start_job(config, job_dir, config_yaml=OmegaConf.to_yaml(cfg, resolve=True))
    except (ConfigError, JobError) as err:
        if not multirun:
            print(f"museum.run: {err}", file=sys.stderr)
            sys.exit(2 if isinstance(err, ConfigError) else 1)
        _record_failure(job_dir, f"{type(err).__name__}: {err}")
        if not isinstance(err, ConfigError):
            _track(config, job_dir, multirun, "FAILED", f"{type(err).__name__}: {err}")
    except KeyboardInterrupt:
        stop_running_job()
        raise
    except Exception as err:  # one failing job must not stop the rest of a sweep
        if not multirun:
            raise
        log.exception("job %s failed", job_dir)
        _record_failure(job_dir, f"{type(err).__name__}: {err}")
    try:
        finish_running_job()  # the job before, whose episodes ran while Hydra composed this one
    except KeyboardInterrupt:
        if job is not None:
            job.abandon()  # its queued episodes went with the pool
        raise
    if job is None:
        return None
    _RUNNING.append((job, job_dir, multirun))
    if multirun and PIPELINE and job.in_pool:
        return None
    return finish_running_job()


def finish_running_job() -> list[dict] | None:
    """Wait for the job whose episodes are in the pool and print its table (in a sweep: or record its
    failure); its rows, or None. On Ctrl-C or SIGTERM the job records the stop, and the interrupt goes on."""
    from museum.jobs.job import JobError, format_table

    if not _RUNNING:
        return None
    job, job_dir, multirun = _RUNNING.pop()
    try:
        rows = job.finish()
    except KeyboardInterrupt:
        _track(job.cfg, job_dir, multirun, "KILLED")
        raise
    except JobError as err:
        _track(job.cfg, job_dir, multirun, "FAILED", f"{type(err).__name__}: {err}")
        if not multirun:
            print(f"museum.run: {err}", file=sys.stderr)
            sys.exit(1)
        _record_failure(job_dir, f"{type(err).__name__}: {err}")
        return None
    except Exception as err:  # one failing job must not stop the rest of a sweep
        _track(job.cfg, job_dir, multirun, "FAILED", f"{type(err).__name__}: {err}")
        if not multirun:
            raise
        log.exception("job %s failed", job_dir)
        _record_failure(job_dir, f"{type(err).__name__}: {err}")
        return None
    _track(job.cfg, job_dir, multirun)
    print(f"\n{job_dir}\n{format_table(rows)}")
    return rows


def _check_tracker(config) -> None:
    """The tracker the config asks for answers (museum.jobs.tracking), as a ConfigError naming it otherwise."""
    if config.tracking.name == "none":
        return
    from museum.jobs.tracking import TrackingError, tracker_for

    try:
        tracker_for(config)
    except TrackingError as err:
        raise ConfigError(str(err)) from None


def _track(config, job_dir: Path, multirun: bool, status: str | None = None, error: str = "") -> None:
    """Send a job to its tracker; a tracker that fails now costs a line, not the job's results."""
    if config is None or config.tracking.name == "none":
        return
    from museum.jobs.tracking import job_done

    try:
        job_done(config, job_dir, multirun, status, error)
    except Exception as err:  # the results are stored; `museum-runs export` can send them later
        log.error(f"job {job_dir.name}: could not send it to the tracker ({type(err).__name__}: {err}); its "
                  "results are stored, `museum-runs export --mlflow URI` sends them later")  # fmt: skip


def stop_running_job() -> None:
    """Stop the worker pool now and record the stop of the job whose episodes were in it."""
    from museum.jobs.job import stop_pool

    if _RUNNING:
        job, job_dir, multirun = _RUNNING.pop()
        stop_pool()
        job.abandon()
        _track(job.cfg, job_dir, multirun, "KILLED")


def _record_hydra_files(job_dir: Path, multirun: bool) -> None:
    """Record in the manifests (``museum.files.written``) what Hydra wrote for this run: in a sweep, the job dir
    itself and the sweep's multirun.yaml; the job's ``.hydra`` files."""
    from museum.files.written import record

    hydra_dir = job_dir / ".hydra"
    if multirun:
        sweep_files = [n for n in ("multirun.yaml",) if (job_dir.parent / n).is_file()]
        record(job_dir.parent, f"{job_dir.name}/", *sweep_files)
    if hydra_dir.is_dir():
        record(job_dir, ".hydra/")
        record(
            hydra_dir,
            *(n for n in ("config.yaml", "hydra.yaml", "overrides.yaml") if (hydra_dir / n).is_file()),
        )


def _record_failure(job_dir: Path, error: str) -> None:
    import json

    from museum.files.written import record, write_recorded

    log.error("job %s failed: %s", job_dir.name, error)
    path = failure_path(job_dir)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        record(path.parent.parent, f"{path.parent.name}/")
        write_recorded(path, json.dumps({"status": "failed", "error": error}, indent=1))
    except OSError as err:  # a full or read-only disk: the line above is all we can leave
        log.error("could not record the failure in %s: %s", path, err.strerror)


# an absolute path: the same from a checkout (museum/conf links to conf/), a wheel and a console script
@hydra.main(version_base=None, config_path=str(CONF_DIR.resolve()), config_name="config")
def main(cfg: DictConfig) -> None:
    run_from_hydra(cfg)


def hydra_error_text(err: Exception, sep: str = "\n") -> str:
    """Hydra's or OmegaConf's message for a bad override, with its cause, as Hydra itself prints it."""
    cause = err.__cause__
    return f"{err}{sep}{cause}" if cause is not None and str(cause) not in str(err) else str(err)


# what to do about a launcher error the launcher's own words do not say; keyed by launcher, then by a phrase
# of its message
LAUNCHER_HINTS = {
    "ray": {
        "existing cluster": (
            "Ray joins the cluster at RAY_ADDRESS, else the one `ray start` left running on this machine, and "
            "takes resource settings (num_cpus, num_gpus, object_store_memory, resources) only for a Ray it "
            "starts itself: drop those overrides, or add hydra.launcher.ray.init.address=local to start a new "
            "local Ray."
        ),
    },
}


def launcher_error_text(err: Exception) -> str | None:
    """One paragraph for an error raised inside a Hydra launcher plugin (a Ray that cannot start or be joined,
    a submitit that cannot submit), or None when no launcher raised it. A file-system fault (an OSError with
    an errno) is left to the writable-dir message."""
    import traceback

    if isinstance(err, OSError) and err.errno is not None:
        return None
    modules = [frame.f_globals.get("__name__", "") for frame, _ in traceback.walk_tb(err.__traceback__)]
    plugins = [name for name in modules if name.startswith("hydra_plugins.")]
    if not plugins:
        return None
    launcher = plugins[-1].split(".")[1].removeprefix("hydra_").removesuffix("_launcher")
    hints = [hint for phrase, hint in LAUNCHER_HINTS.get(launcher, {}).items() if phrase in str(err)]
    what = f"the {launcher} launcher stopped the sweep: {type(err).__name__}: {err}".rstrip()
    return " ".join(
        [
            what if what.endswith((".", "!", "?")) else what + ".",
            *hints,
            "Its settings are under hydra.launcher (the launcher=... presets are in conf/launcher/); "
            "HYDRA_FULL_ERROR=1 shows the trace.",
        ]
    )


def _ignore_stops_from_now() -> None:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _end_tracked_sweep(status: str) -> None:
    from museum.jobs.tracking import end_sweep

    try:
        end_sweep(status)
    except Exception as err:  # the tracker went away meanwhile
        log.error(f"could not end the sweep's tracked run ({type(err).__name__}: {err})")


def _raised_by_hydra(err: Exception) -> bool:
    """The error was raised in Hydra's own code (its reading of the command line and defaults)."""
    import traceback

    frames = list(traceback.walk_tb(err.__traceback__))
    return bool(frames) and frames[-1][0].f_globals.get("__name__", "").startswith("hydra.")


def _stop_with_parent() -> None:
    """When started by a pipeline (PARENT_ENV), SIGTERM ourselves once it dies, even by kill -9."""
    import os
    import signal

    from museum.files.procs import on_death

    parent = os.environ.get(PARENT_ENV, "")
    if parent.isdigit():
        on_death(int(parent), lambda: os.kill(os.getpid(), signal.SIGTERM), every=0.5)


HYDRA_FLAGS_WITH_VALUE = {"--cfg", "-c", "--package", "-p", "--info", "-i", "--config-path", "-cp",
                          "--config-name", "-cn", "--config-dir", "-cd", "--shell-completion", "-sc",
                          "--experimental-rerun"}  # fmt: skip
"""Hydra's command-line flags that take the next argument as their value (``python -m museum.run --help``)"""


def _override_values(value) -> list:
    """The values an override's value stands for: each choice of a sweep, or the one value."""
    from hydra.core.override_parser.types import ChoiceSweep, Glob

    if isinstance(value, ChoiceSweep):
        return list(value.list)
    if isinstance(value, Glob):
        return []  # a glob of a group's option names: strings
    return [value]


def bool_fields() -> set[str]:
    """Every config field that is true or false, by its dotted name (``resume``, ``mode.coordination``)."""
    import dataclasses

    from museum.config import MODE_SCHEMAS, SECTIONS, Config

    out = {f.name for f in dataclasses.fields(Config) if f.type == "bool"}
    for where, schemas in (*((n, [c]) for n, c in SECTIONS.items()), ("mode", MODE_SCHEMAS.values())):
        out |= {
            f"{where}.{f.name}" for schema in schemas for f in dataclasses.fields(schema) if f.type == "bool"
        }
    return out


OPTION_EXTRAS = {
    ("launcher", "slurm"): ("hydra_plugins.hydra_submitit_launcher", "slurm"),
    ("launcher", "submitit_local"): ("hydra_plugins.hydra_submitit_launcher", "slurm"),
    ("launcher", "ray"): ("hydra_plugins.hydra_ray_launcher", "ray"),
    ("tracking", "mlflow"): ("mlflow", "mlflow"),
}
"""(config group, option) -> (the module it needs, the pyproject extra that installs it)"""


def missing_extra(group: str, option: str) -> str | None:
    """One line naming the extra to install, when ``group=option`` needs a module that is not installed."""
    import importlib.util

    module, extra = OPTION_EXTRAS.get((group, option), (None, None))
    if module is None:
        return None
    try:
        found = importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        found = False
    if found:
        return None
    return (f"{group}={option} needs the optional dependency {extra!r}, which is not installed: "
            f"pip install 'museum[{extra}]' (from a clone: pip install -e '.[{extra}]').")  # fmt: skip


def override_problem(args: list[str]) -> str | None:
    """One paragraph for an override whose value Hydra would take in the wrong sense: a config group given
    something other than an option's name (``mode=1``, ``record=false``: Hydra's traceback), a true/false
    field given a number (``resume=1``: OmegaConf would read it as true), or an option whose extra is not
    installed (``launcher=ray``: Hydra's "Could not find"). None when every override is fine, or when one
    does not parse (Hydra then says why)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from museum.config import CONF_DIR

    overrides, skip = [], False
    for arg in args:
        if skip or arg.startswith("-"):
            skip = arg in HYDRA_FLAGS_WITH_VALUE
            continue
        if "=" in arg:
            overrides.append(arg)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except HydraException:
        return None
    groups = {p.name for p in CONF_DIR.iterdir() if p.is_dir() and p.name != "hydra"}
    bools = bool_fields()
    for o in parsed:
        key = o.key_or_group
        values = _override_values(o.value())
        if key in groups:
            items = [item for v in values for item in (v if isinstance(v, list) else [v])]  # mode=[a,b]
            bad = [v for v in items if not isinstance(v, str)]
            if bad:
                options = sorted(p.stem for p in (CONF_DIR / key).glob("*.yaml"))
                return (f"{key}={bad[0]!r} is not allowed: {key} is a config group, and takes the name of "
                        f"one of its options: {', '.join(options)}.")  # fmt: skip
            for option in items:
                if (needs := missing_extra(key, option)) is not None:
                    return needs
        elif key.removeprefix("+") in bools:
            bad = [v for v in values if not isinstance(v, bool)]
            if bad:
                return f"{key}={bad[0]!r} is not allowed; {key} must be true or false."
    return None


def quick_help(argv: list[str]) -> str | None:
    """``museum-run --help`` alone, printed from conf/hydra/help/museum.yaml without composing a config
    (Hydra takes 2 s for that; this, a few ms): the text Hydra prints, which a test holds equal. None for
    anything else (``--help`` with overrides goes to Hydra)."""
    if argv not in (["--help"], ["-h"]):
        return None
    import string

    import yaml

    help_conf = yaml.safe_load((CONF_DIR / "hydra" / "help" / "museum.yaml").read_text())
    text = help_conf["template"]
    for part in ("header", "footer"):
        text = text.replace(f"${{hydra.help.{part}}}", help_conf[part])
    return string.Template(text).safe_substitute()  # "$$" -> "$", as Hydra's own rendering does


WARM = "--warm"
"""``museum-run --warm``: compile the simulator into numba's cache now (the README's set-up runs it)"""


def warm() -> str:
    """Compile the simulator for this machine into numba's cache, or load it from there: the kernel every
    episode worker runs (``museum.jobs.warm``) and the environment's entry points. The compile takes about a
    minute on 2 cores, once per machine (museum says so in one line while it runs); this makes that wait
    part of the set-up instead of the first run. Returns the line to print."""
    import time

    start = time.perf_counter()
    import museum.jobs.warm  # noqa: F401  (importing it runs one step of the kernel)
    from museum.config import Config, LearnMode
    from museum.env import parallel_env

    parallel_env(Config(mode=LearnMode(), steps=2), observation_type="local").reset(seed=0)
    return (
        f"museum-run --warm: the simulator is in numba's cache ({time.perf_counter() - start:.1f} s); "
        "every run loads it from there in about a second"
    )


def cli() -> None:
    """Entry point (``_cli``). Once the work is done, Ctrl-C and SIGTERM are ignored for the fraction of a
    second the interpreter takes to tear down: its signal handlers are reset to the default by then, and a
    stop there ended the process with a silent -15, or printed 'Exception ignored', after a run that had
    written everything. The exit status is the run's."""
    try:
        _cli()
    finally:
        _ignore_stops_from_now()


def _cli() -> None:
    """Hydra's main, with Ctrl-C, SIGTERM, a bad override, a launcher that fails (Ray that cannot
    start or be joined) and an environment fault (a full, read-only or missing disk, met by Hydra itself while
    it makes the run dir) each ending in one paragraph."""
    import os

    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from museum.files.atomic import os_error_text
    from museum.files.procs import stop_on_sigterm

    quick = quick_help(sys.argv[1:])
    if quick is not None:
        print(quick)
        return
    if sys.argv[1:] == [WARM]:
        print(warm(), flush=True)
        return
    problem = override_problem(sys.argv[1:])
    if problem is not None:
        print(f"museum.run: {problem}", file=sys.stderr)
        sys.exit(2)
    register_configs()
    user_wants_traces = "HYDRA_FULL_ERROR" in os.environ
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises instead of printing a trace; we print one line
    try:
        stop_on_sigterm()
        _stop_with_parent()
        try:
            main()
        except KeyboardInterrupt:
            stop_running_job()
            _end_tracked_sweep("KILLED")
            raise
        except BaseException:
            finish_running_job()  # what stopped the sweep is not the queued job's fault: it still finishes
            raise
    except (HydraException, OmegaConfBaseException) as err:  # before OSError: a missing config is both
        if user_wants_traces:
            raise
        print(f"museum.run: {hydra_error_text(err)}", file=sys.stderr)
        sys.exit(2)
    except Exception as err:  # a launcher's first: Ray's ConnectionError is an OSError but no disk's fault
        if user_wants_traces:
            raise
        launcher_text = launcher_error_text(err)
        if launcher_text is not None:
            print(f"museum.run: {launcher_text}", file=sys.stderr)
            sys.exit(1)
        if isinstance(err, ValueError) and _raised_by_hydra(err):  # its command line, as Hydra reads it
            print(f"museum.run: {err}", file=sys.stderr)
            sys.exit(2)
        if not isinstance(err, OSError):
            raise
        print(f"museum.run: {os_error_text(err)}; give a writable run or sweep dir (hydra.run.dir=..., "
              "hydra.sweep.dir=...).", file=sys.stderr)  # fmt: skip
        sys.exit(1)
    except KeyboardInterrupt:
        print(
            "museum.run: stopped; every finished episode log is kept (job.json counts them), "
            "rerun the same command to resume.",
            file=sys.stderr,
        )
        sys.exit(130)


if __name__ == "__main__":
    # `python -m museum.run` runs this file as __main__; the sweep's callback sets PIPELINE and finishes the
    # running job in the module museum.run, so the jobs must run from that module too
    from museum.run import cli as museum_run_cli

    museum_run_cli()
