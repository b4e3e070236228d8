"""MLflow tracking: every job an MLflow run, nested under one parent run per sweep (``tracking=mlflow``).

A run is made from what the job stored -- ``job.json``, ``summary.csv``, the resolved config -- so the
same function serves a job as it finishes and ``museum-runs export`` of jobs run without tracking
(``sync_job``). A run is keyed by its job's configuration hash and folder (the tag ``museum.run_key``):
tracking or exporting a job again updates its run, adding only the episodes it lacks, and never makes a
second one. A run holds:

- params: the resolved config, flattened to dotted names (``learn.alpha``), as the run catalog names them;
- tags: the package and code versions, the git commit and dirty flag, the config hash, the job folder,
  and the folder of the episode logs (the logs themselves are copied only with ``tracking.log_episodes``);
- metrics: each episode's metrics at ``step`` = the episode index, and the job's means (``<metric>_mean``);
- artifacts: job.json, summary.csv and the resolved config;
- status: FINISHED, FAILED (with the error as a tag) or KILLED (Ctrl-C, SIGTERM) -- never left RUNNING.

The default tracking URI is an embedded store, ``sqlite:///<cwd>/outputs/mlflow.db``, with artifacts in
``outputs/mlartifacts``. mlflow is imported only here, and only when tracking is asked for.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

from museum.files.stored import JOB_METRICS, flat_config, job_config, number, read_json, summary_rows

EXTRA = 'pip install -e ".[mlflow]" (or pip install "mlflow>=3,<4")'
RUN_KEY, SWEEP_KEY = "museum.run_key", "museum.sweep_key"
STATUS = {"complete": "FINISHED", "interrupted": "KILLED", "failed": "FAILED"}
"""a job's status (job.json) as an MLflow run status"""


class TrackingError(Exception):
    """The tracker cannot be used; the message names the URI and what to do."""


def default_uri() -> str:
    return f"sqlite:///{(Path.cwd() / 'outputs' / 'mlflow.db').resolve()}"


def _client(uri: str):
    """An MlflowClient for ``uri`` that has answered once; TrackingError otherwise."""
    try:
        from mlflow.tracking import MlflowClient
    except ImportError:
        raise TrackingError(f"tracking=mlflow needs the mlflow extra: {EXTRA}.") from None
    if uri.startswith("sqlite:///"):
        try:
            Path(uri.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise TrackingError(f"tracking.uri={uri}: cannot make its folder ({err.strerror}).") from None
    elif not uri.startswith(("http://", "https://", "file:", "databricks", "postgresql", "mysql", "mssql")):
        raise TrackingError(f"tracking.uri={uri!r} is not a tracking URI; give sqlite:///PATH/mlflow.db, "
                            "http://HOST:PORT (a tracking server), or '' for sqlite:///outputs/mlflow.db.")  # fmt: skip
    import logging
    import os

    for name in ("mlflow", "alembic"):  # their INFO lines on creating a store are not the user's business
        logging.getLogger(name).setLevel(logging.WARNING)
    os.environ.setdefault(
        "MLFLOW_HTTP_REQUEST_MAX_RETRIES", "0"
    )  # an unreachable server: at once, not minutes
    os.environ.setdefault("MLFLOW_HTTP_REQUEST_TIMEOUT", "5")
    client = MlflowClient(tracking_uri=uri)
    try:
        client.search_experiments(max_results=1)
    except Exception as err:  # any failure to answer is the user's tracker, not museum's
        first = str(err).strip().splitlines()[0][:300] if str(err).strip() else type(err).__name__
        raise TrackingError(f"the tracker at tracking.uri={uri} cannot be reached ({first}); start it, fix the "
                            "URI, or leave tracking.uri empty for the embedded store.") from None  # fmt: skip
    return client


def _experiment(client, name: str, uri: str) -> str:
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    location = None
    if uri.startswith("sqlite:///"):
        location = (Path(uri.removeprefix("sqlite:///")).parent / "mlartifacts").resolve().as_uri()
    return client.create_experiment(name, artifact_location=location)


class Tracker:
    """An MLflow client and experiment, checked at once (``TrackingError``)."""

    def __init__(self, uri: str = "", experiment: str = "museum"):
        self.uri = uri or default_uri()
        self.client = _client(self.uri)
        self.experiment_id = _experiment(self.client, experiment, self.uri)

    def _find(self, tag: str, value: str):
        runs = self.client.search_runs(
            [self.experiment_id], filter_string=f"tags.`{tag}` = '{value}'", max_results=1
        )
        return runs[0] if runs else None

    def parent(self, sweep_dir: Path, status: str | None = None) -> str:
        """The parent run of a sweep (made once, by its folder); ``status`` ends it."""
        key = _digest(str(Path(sweep_dir).resolve()))
        found = self._find(SWEEP_KEY, key)
        run_id = found.info.run_id if found else self.client.create_run(
            self.experiment_id, run_name=Path(sweep_dir).name,
            tags={SWEEP_KEY: key, "museum.sweep_dir": str(Path(sweep_dir).resolve())},
        ).info.run_id  # fmt: skip
        if status is not None:
            self.client.set_terminated(run_id, status)
        return run_id

    def sync_job(self, job_dir: Path, status: str | None = None, error: str = "", parent_id: str | None = None,
                 log_episodes: bool = False) -> str:  # fmt: skip
        """Make or update the run of the job stored in ``job_dir``; its status from job.json unless given."""
        from mlflow.entities import Metric, Param, RunTag

        job_dir = Path(job_dir).resolve()
        info = read_json(job_dir / "job.json")
        config = job_config(job_dir, info)
        key = _digest(f"{info.get('config_hash', '')}\0{job_dir}")
        found = self._find(RUN_KEY, key)
        rows = summary_rows(job_dir)
        if found is None:
            tags = {RUN_KEY: key, "museum.job_dir": str(job_dir), "museum.episode_logs": str(job_dir / "episodes"),
                    "museum.config_hash": str(info.get("config_hash", "")), "museum.version": str(info.get("version", "")),
                    "museum.code": str(info.get("code", "")), "git_commit": str(info.get("git_commit", "")),
                    "git_dirty": str(info.get("git_dirty", ""))}  # fmt: skip
            if parent_id:
                tags["mlflow.parentRunId"] = parent_id
            run = self.client.create_run(self.experiment_id, start_time=_ms(info.get("started")), tags=tags,
                                         run_name=job_dir.name)  # fmt: skip
            run_id, logged = run.info.run_id, set()
            params = [Param(k, str(v)[:6000]) for k, v in sorted(flat_config(config).items())]
            for first in range(0, len(params), 100):  # MLflow takes at most 100 params a batch
                self.client.log_batch(run_id, params=params[first : first + 100])
        else:
            run_id = found.info.run_id
            logged = {int(m.step) for m in self.client.get_metric_history(run_id, "waste_pct")}
        now = int(time.time() * 1000)
        metrics = []
        for row in rows:
            k = int(float(row.get("episode", -1)))
            if k in logged:
                continue
            metrics += [Metric(m, v, now, k) for m in JOB_METRICS if (v := number(row.get(m))) is not None]
        for m in JOB_METRICS:
            values = [v for v in (number(r.get(m)) for r in rows) if v is not None]
            if values and (metrics or found is None):
                metrics.append(Metric(f"{m}_mean", sum(values) / len(values), now, 0))
        for first in range(0, len(metrics), 1000):
            self.client.log_batch(run_id, metrics=metrics[first : first + 1000])
        for name in ("job.json", "summary.csv", ".hydra/config.yaml"):
            if (job_dir / name).is_file():
                self.client.log_artifact(run_id, str(job_dir / name))
        if log_episodes and (job_dir / "episodes").is_dir():
            for log in sorted((job_dir / "episodes").glob("ep_*.mcap")):
                self.client.log_artifact(run_id, str(log), "episodes")
        status = status or STATUS.get(str(info.get("status")), "FAILED")
        error = error or str(info.get("error", "") if status != "FINISHED" else "")
        if error:
            self.client.log_batch(run_id, tags=[RunTag("museum.error", error[:5000])])
        self.client.set_terminated(
            run_id, status, end_time=_ms(info.get("finished")) if status == "FINISHED" else None
        )
        return run_id


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _ms(stamp) -> int | None:
    """An ISO time of job.json in milliseconds since the epoch (MLflow's unit)."""
    if not stamp:
        return None
    from datetime import datetime

    try:
        return int(datetime.fromisoformat(str(stamp)).timestamp() * 1000)
    except ValueError:
        return None


# --- the live hooks of museum.run ------------------------------------------------------------------------

_SWEEP: dict = {}
"""the tracker and parent run of the sweep this process runs (set by the sweep's start)"""


def tracker_for(cfg) -> Tracker | None:
    """The tracker a job's config asks for (None: tracking=none); TrackingError when it cannot be used."""
    t = cfg.tracking
    if t.name != "mlflow":
        return None
    cached = _SWEEP.get("tracker")
    if cached is not None and cached.uri == (t.uri or default_uri()):
        return cached
    return Tracker(t.uri, t.experiment)


def start_sweep(cfg, sweep_dir: Path) -> None:
    """Make the sweep's parent run before its jobs (they find it by the sweep's folder)."""
    tracker = tracker_for(cfg)
    if tracker is not None:
        _SWEEP.update(tracker=tracker, parent=tracker.parent(sweep_dir), sweep_dir=sweep_dir)


def end_sweep(status: str) -> None:
    """End the sweep's parent run (FINISHED, FAILED or KILLED), if this process made one."""
    if "parent" in _SWEEP:
        _SWEEP["tracker"].client.set_terminated(_SWEEP["parent"], status)
        _SWEEP.clear()


def job_done(cfg, job_dir: Path, multirun: bool, status: str | None = None, error: str = "") -> None:
    """Track a job that has stored its result (or failed, or was stopped: ``status``)."""
    tracker = tracker_for(cfg)
    if tracker is None:
        return
    parent = tracker.parent(job_dir.parent) if multirun else None
    tracker.sync_job(
        job_dir, status=status, error=error, parent_id=parent, log_episodes=cfg.tracking.log_episodes
    )
