"""MLflow tracking (museum.jobs.tracking, tracking=mlflow, museum-runs export) against the real mlflow library and
a temporary sqlite store: each job a run with its params, metrics and status, nested under its sweep's run;
a re-export adds nothing; a stopped job reads KILLED; a tracker that cannot be used is one paragraph first."""

import importlib.util
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# found, not imported: importing mlflow takes 1.7 s, paid by every pytest process that collects this file
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("mlflow") is None,
    reason="the mlflow extra: pip install -e '.[mlflow]' (CI installs it)",
)

from tests.conftest import run_module  # noqa: E402


def client(uri: str):
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def runs_of(uri: str) -> list:
    c = client(uri)
    experiment = c.get_experiment_by_name("museum")
    return c.search_runs([experiment.experiment_id]) if experiment else []


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """A two-job learn.alpha sweep tracked into a sqlite store."""
    root = tmp_path_factory.mktemp("tracked")
    uri = f"sqlite:///{root}/mlflow.db"
    done = run_module("museum.run", "-m", "mode=learn", "learn.alpha=0.2,0.6", "episodes=3", "steps=300",
                      "tracking=mlflow", f"tracking.uri={uri}", f"hydra.sweep.dir={root}/sweep", "progress=false",
                      cwd=root, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return root, uri


def test_each_job_of_a_sweep_is_a_run_with_its_params_metrics_and_status(tracked):
    root, uri = tracked
    found = runs_of(uri)
    parents = [r for r in found if "museum.sweep_key" in r.data.tags]
    jobs = sorted(
        (r for r in found if "museum.run_key" in r.data.tags), key=lambda r: r.data.params["learn.alpha"]
    )
    assert len(parents) == 1 and parents[0].info.status == "FINISHED"
    assert [r.data.params["learn.alpha"] for r in jobs] == ["0.2", "0.6"]
    c = client(uri)
    for run in jobs:
        assert run.info.status == "FINISHED"
        assert run.data.tags["mlflow.parentRunId"] == parents[0].info.run_id
        assert run.data.params["mode.name"] == "learn" and run.data.params["scenario.n_robots"] == "2"
        job_dir = run.data.tags["museum.job_dir"]
        info = json.loads(Path(job_dir, "job.json").read_text())
        assert (
            run.data.tags["museum.code"] == info["code"]
            and run.data.tags["museum.config_hash"] == info["config_hash"]
        )
        history = c.get_metric_history(run.info.run_id, "waste_pct")
        import csv

        with open(f"{job_dir}/summary.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        assert sorted(m.step for m in history) == [0, 1, 2]
        assert sorted(m.value for m in history) == sorted(float(r["waste_pct"]) for r in rows)
        mean = sum(float(r["waste_pct"]) for r in rows) / len(rows)
        assert run.data.metrics["waste_pct_mean"] == pytest.approx(mean)
        artifacts = {a.path for a in c.list_artifacts(run.info.run_id)}
        assert {"job.json", "summary.csv", "config.yaml"} <= artifacts


def test_export_of_untracked_runs_makes_each_run_once(tmp_path):
    done = run_module("museum.run", "-m", "mode=apf,learn", "episodes=2", "steps=200",
                      f"hydra.sweep.dir={tmp_path}/sweep", "progress=false", cwd=tmp_path, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    uri = f"sqlite:///{tmp_path}/export.db"
    for _ in range(2):
        out = run_module(
            "museum.analysis.runs", "export", "--mlflow", uri, str(tmp_path / "sweep"), cwd=tmp_path
        )
        assert out.returncode == 0, out.stderr
        found = runs_of(uri)
        assert len(found) == 3  # two jobs and their sweep
        for run in found:
            if "museum.run_key" in run.data.tags:
                assert len(client(uri).get_metric_history(run.info.run_id, "waste_pct")) == 2


def test_a_stopped_job_reads_killed_and_an_interrupted_one_exports_killed(tmp_path):
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    proc = subprocess.Popen(
        [sys.executable, "-m", "museum.run", "episodes=200", "steps=20000", "tracking=mlflow", f"tracking.uri={uri}",
         f"hydra.run.dir={tmp_path}/run", "progress=false"],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not list((tmp_path / "run" / "episodes").glob("ep_*.mcap")) and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    (run,) = runs_of(uri)
    assert run.info.status == "KILLED"
    out = run_module("museum.analysis.runs", "export", "--mlflow", f"sqlite:///{tmp_path}/other.db", str(tmp_path / "run"),
                     cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr
    (exported,) = runs_of(f"sqlite:///{tmp_path}/other.db")
    assert exported.info.status == "KILLED"


@pytest.mark.parametrize(
    "uri, needle", [("http://127.0.0.1:9", "cannot be reached"), ("bogus", "is not a tracking URI")]
)
def test_a_tracker_that_cannot_be_used_is_one_paragraph_before_any_episode(tmp_path, uri, needle):
    done = run_module("museum.run", "episodes=1", "steps=50", "tracking=mlflow", f"tracking.uri={uri}",
                      f"hydra.run.dir={tmp_path}/run", cwd=tmp_path, timeout=120)  # fmt: skip
    assert done.returncode == 2 and needle in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "run" / "episodes").exists()


def test_a_missing_extra_names_it(monkeypatch):
    from museum.jobs import tracking

    monkeypatch.setitem(sys.modules, "mlflow.tracking", None)
    with pytest.raises(tracking.TrackingError, match=r"pip install -e \".\[mlflow\]\""):
        tracking.Tracker("sqlite:////nonexistent/x.db")
