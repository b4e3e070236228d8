"""Hydra callbacks: what a sweep reports when it ends."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger("museum")


def _read(path: Path) -> dict | None:
    try:
        info = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return info if isinstance(info, dict) else None


def sweep_status(sweep_dir: Path) -> dict:
    """Every job dir under ``sweep_dir`` with its status ('complete', 'failed', 'interrupted' or 'missing')
    and error: a failure recorded by this sweep first, else the job's own job.json."""
    from museum.run import failure_path

    jobs = {}
    for job_dir in sorted(p for p in Path(sweep_dir).iterdir() if p.is_dir() and (p / ".hydra").is_dir()):
        info = _read(failure_path(job_dir)) or _read(job_dir / "job.json")
        if info is None:
            info = {"status": "missing", "error": "no job.json: the job did not finish"}
        jobs[job_dir.name] = {"status": info.get("status"), "error": info.get("error")}
    return jobs


BASIC_LAUNCHER = "hydra._internal.core_plugins.basic_launcher.BasicLauncher"


class SweepReport(Callback):
    """At the start of a multirun on the local launcher, start the episode workers while Hydra composes
    the jobs, compose each job once (``museum.jobs.compose_once``), and let each job return once its episodes are
    queued (``museum.run.PIPELINE``); at its end, finish the last job, list the failed jobs with their errors
    and write ``sweep.json``."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from omegaconf import OmegaConf

        from museum.config import from_dict

        try:
            tree = OmegaConf.to_container(config, resolve=False)
            tree.pop("hydra", None)
            primary = from_dict(OmegaConf.to_container(OmegaConf.create(tree), resolve=True))
        except Exception:  # the jobs themselves report a bad config; there is just no early pool then
            return
        if primary.tracking.name != "none":
            self._start_tracking(primary, Path(config.hydra.sweep.dir))
        # other launchers run each job in a process of their own, which makes its own pool
        if config.hydra.launcher.get("_target_") != BASIC_LAUNCHER:
            return
        from museum import run
        from museum.jobs.compose_once import keep_checked_configs
        from museum.jobs.job import start_pool_in_background, worker_count

        keep_checked_configs()
        start_pool_in_background(worker_count(primary))
        run.PIPELINE = True  # each job finishes the one before it; on_multirun_end finishes the last

    @staticmethod
    def _start_tracking(primary, sweep_dir: Path) -> None:
        """The sweep's parent run, made before its jobs; a tracker that cannot be used is each job's error."""
        from museum.jobs.tracking import TrackingError, start_sweep

        try:
            start_sweep(primary, sweep_dir)
        except TrackingError:
            pass

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from museum import run
        from museum.jobs.compose_once import compose_every_time

        compose_every_time()
        run.finish_running_job()
        run.PIPELINE = False
        sweep_dir = Path(config.hydra.sweep.dir)
        if not sweep_dir.is_dir():
            return
        from museum.files.written import record, write_recorded

        jobs = sweep_status(sweep_dir)
        if (sweep_dir / "multirun.yaml").is_file():
            record(sweep_dir, "multirun.yaml")  # Hydra's, for this sweep
        try:
            write_recorded(sweep_dir / "sweep.json", json.dumps(jobs, indent=1))
        except OSError as err:
            log.error(f"could not write {sweep_dir / 'sweep.json'}: {err.strerror}")
        bad = {name: job for name, job in jobs.items() if job["status"] != "complete"}
        from museum.jobs.tracking import end_sweep

        try:
            end_sweep("FAILED" if bad else "FINISHED")
        except Exception as err:  # the tracker went away meanwhile
            log.error(f"could not end the sweep's tracked run ({type(err).__name__}: {err})")
        log.info(f"sweep {sweep_dir}: {len(jobs) - len(bad)} of {len(jobs)} jobs complete")
        for name, job in bad.items():
            log.error(f"  {job['status']}: {name}: {job['error']}")
        if bad:
            raise SystemExit(1)  # the other jobs finished; the exit status still says the sweep is not whole
