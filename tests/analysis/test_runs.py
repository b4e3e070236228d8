"""The run catalog (analysis.runs, museum-runs): every stored job listed, filtered, sorted and compared
from what is stored, with config fields by their dotted names."""

import csv
import json
import math
import shutil
from pathlib import Path

import pytest

from museum.analysis import runs
from tests.conftest import run_module


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A four-value learn.alpha sweep of 3 short episodes each."""
    root = tmp_path_factory.mktemp("runs")
    done = run_module("museum.run", "-m", "mode=learn", "learn.alpha=0.1,0.3,0.5,0.7", "episodes=3", "steps=400",
                      f"hydra.sweep.dir={root}/sweep", "progress=false", cwd=root, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return root


def listing(*args) -> tuple[int, str, str]:
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = runs.main([*map(str, args)])
    return status, out.getvalue(), err.getvalue()


def as_csv(text: str) -> list[dict]:
    return list(csv.DictReader(text.splitlines()))


def test_every_job_is_listed_with_its_varying_field_its_status_and_metrics(sweep):
    status, out, _ = listing(sweep, "--format", "csv")
    assert status == 0
    rows = as_csv(out)
    assert [r["learn.alpha"] for r in rows] == ["0.1", "0.3", "0.5", "0.7"]
    assert all(r["status"] == "complete" and r["episodes"] == "3" for r in rows)
    assert "mode.name" not in rows[0]  # the same in every job: not a column
    for r in rows:
        waste = [float(e["waste_pct"]) for e in runs.summary_rows(Path(r["job"]))]
        mean, low, high = runs.mean_interval(waste)
        assert float(r["waste_pct"]) == pytest.approx(mean, rel=1e-5)
        assert float(r["waste_pct_low"]) == pytest.approx(low, rel=1e-5)
        assert float(r["waste_pct_high"]) == pytest.approx(high, rel=1e-5)
        assert r["code"].startswith("0.") and "+" in r["code"]


def test_the_interval_is_the_t_interval_by_hand():
    mean, low, high = runs.mean_interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and high - mean == pytest.approx(4.303 * 1.0 / math.sqrt(3))
    assert math.isnan(runs.mean_interval([5.0])[1])


@pytest.mark.parametrize(
    "where, alphas",
    [
        (["learn.alpha=0.3,0.5"], ["0.3", "0.5"]),
        (["learn.alpha!=0.3"], ["0.1", "0.5", "0.7"]),
        (["learn.alpha>0.4"], ["0.5", "0.7"]),
        (["learn.alpha<=0.3"], ["0.1", "0.3"]),
        (["learn.alpha>0.2", "learn.alpha<0.6"], ["0.3", "0.5"]),
        (["mode.name=learn", "status=complete"], ["0.1", "0.3", "0.5", "0.7"]),
        (["mode.name=apf"], []),
    ],
)
def test_where_selects(sweep, where, alphas):
    args = [a for w in where for a in ("--where", w)]
    status, out, _ = listing(sweep, *args, "--columns", "learn.alpha", "--format", "csv")
    assert status == 0 and [r["learn.alpha"] for r in as_csv(out)] == alphas


def test_sort_columns_and_formats(sweep):
    _, out, _ = listing(
        sweep, "--sort=-learn.alpha", "--columns", "learn.alpha,waste_pct", "--format", "json"
    )
    rows = json.loads(out)
    assert [r["learn.alpha"] for r in rows] == [0.7, 0.5, 0.3, 0.1]
    assert set(rows[0]) == {"learn.alpha", "waste_pct", "waste_pct_low", "waste_pct_high"}
    _, out, _ = listing(sweep, "--columns", "learn.alpha,status", "--format", "markdown")
    assert out.splitlines()[0] == "| learn.alpha | status |" and len(out.splitlines()) == 6
    _, out, _ = listing(sweep, "--columns", "learn.alpha,waste_pct", "--format", "table")
    assert out.splitlines()[0].split() == ["learn.alpha", "waste_pct"] and "(4 jobs)" in out


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--where", "learn.alpha"], "is not a condition"),
        (["--where", "learn.alfa=0.3"], "no listed job has a field 'learn.alfa'"),
        (["--where", "mode.name>3"], "not a number"),
        (["--sort", "nothing"], "--sort nothing"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(sweep, args, needle):
    status, _, err = listing(sweep, *args)
    assert status == 2 and needle in err and "Traceback" not in err


def test_a_missing_folder_is_one_line(tmp_path):
    status, _, err = listing(tmp_path / "nowhere")
    assert status == 2 and "does not exist" in err


def test_partial_failed_and_running_jobs_say_so(sweep, tmp_path):
    from museum.files.folder_lock import FolderLock

    root = tmp_path / "copy"
    shutil.copytree(sweep / "sweep", root)
    jobs = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    info = json.loads((jobs[0] / "job.json").read_text())
    info.update(status="interrupted", complete=2, error="stopped with 2 of 3 episode logs complete")
    (jobs[0] / "job.json").write_text(json.dumps(info))
    (root / ".museum_failures").mkdir(exist_ok=True)
    (root / ".museum_failures" / f"{jobs[1].name}.json").write_text(
        json.dumps({"status": "failed", "error": "JobError: boom"})
    )
    with FolderLock(jobs[2], "a test"):
        _, out, _ = listing(root, "--format", "csv", "--columns", "job,status")
    assert [r["status"] for r in as_csv(out)] == ["partial 2/3", "failed", "running", "complete"]
    _, out, _ = listing(root, "--format", "json", "--columns", "job,status")
    assert json.loads(out)[1]["error"] == "JobError: boom"


def test_a_second_listing_comes_from_the_cache_and_a_changed_job_is_read_again(sweep, tmp_path, monkeypatch):
    root = tmp_path / "copy"
    shutil.copytree(sweep / "sweep", root)
    first = listing(root, "--format", "csv")[1]
    assert (root / runs.CACHE).is_file()
    calls = []
    real = runs.read_job
    monkeypatch.setattr(runs, "read_job", lambda job: calls.append(job) or real(job))
    assert listing(root, "--format", "csv")[1] == first and calls == []
    job = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))[0]
    rows = runs.summary_rows(job)
    rows[0]["waste_pct"] = str(float(rows[0]["waste_pct"]) + 50.0)
    with open(job / "summary.csv", "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=list(rows[0]))
        out.writeheader()
        out.writerows(rows)
    again = as_csv(listing(root, "--format", "csv")[1])
    assert calls == [job] and again[0]["waste_pct"] != as_csv(first)[0]["waste_pct"]


def test_diff_of_two_jobs_pairs_their_episodes_and_names_the_field(sweep):
    import numpy as np

    from museum.analysis.stats import paired_t_test

    jobs = sorted(p for p in (sweep / "sweep").iterdir() if p.is_dir() and not p.name.startswith("."))
    status, out, _ = listing("diff", jobs[0], jobs[3])
    assert status == 0
    assert "learn.alpha: 0.1 -> 0.7" in out and "paired on the 3 episodes" in out
    a, b = (np.array([float(r["waste_pct"]) for r in runs.summary_rows(j)]) for j in (jobs[0], jobs[3]))
    line = next(line for line in out.splitlines() if line.strip().startswith("waste_pct"))
    assert f"= {a.mean() - b.mean():+.4g}" in line and f"p = {paired_t_test(a, b):.3g}" in line
    status, out, _ = listing("diff", "learn.alpha=0.1", "learn.alpha=0.7", "--in", sweep)
    assert status == 0 and "learn.alpha: 0.1 -> 0.7" in out


def test_the_report_has_a_row_per_configuration_with_a_test_against_the_baseline(sweep, tmp_path):
    import re

    import numpy as np

    from museum.analysis.report import CONFIGURATIONS, main

    def table(md: str) -> list[list[str]]:
        block = md.split(f"## {CONFIGURATIONS}")[1].split("\n## ")[0]
        lines = [line for line in block.splitlines() if line.startswith("|")][2:]
        return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]

    assert main([str(sweep / "sweep"), "--out", str(tmp_path / "out")]) == 0
    rows = table((tmp_path / "out" / "report.md").read_text())
    assert [r[0] for r in rows] == ["0.1", "0.3", "0.5", "0.7"] and rows[0][-2] == "baseline"
    jobs = sorted(p for p in (sweep / "sweep").iterdir() if p.is_dir() and not p.name.startswith("."))
    waste = [np.array([float(e["waste_pct"]) for e in runs.summary_rows(j)]) for j in jobs]
    for r, w in zip(rows, waste, strict=True):
        assert r[3].startswith(f"{w.mean():.1f} ")  # waste %, with its (too-few) interval note
    for r, w in zip(rows[1:], waste[1:], strict=True):
        assert r[-2].startswith(f"{(w - waste[0]).mean():.1f}") and r[-1].startswith("paired t p = ")
    assert main([str(sweep / "sweep"), "--out", str(tmp_path / "out"), "--baseline", "learn.alpha=0.5"]) == 0
    rows = table((tmp_path / "out" / "report.md").read_text())
    assert [r[-2] == "baseline" for r in rows] == [False, False, True, False]
    before = (tmp_path / "out" / "report.md").read_bytes()
    assert main([str(sweep / "sweep"), "--out", str(tmp_path / "out"), "--baseline", "learn.alpha=0.9"]) == 2
    assert (tmp_path / "out" / "report.md").read_bytes() == before  # refused: the last report stays
    assert re.search(r"judged on|No claim", (tmp_path / "out" / "report.md").read_text())


def test_config_fields_have_one_name_in_every_file_a_user_reads(sweep, tmp_path):
    """The catalog, episodes.csv, episodes.parquet and summary.csv name a config field alike: learn.alpha."""
    import pandas as pd

    from museum.analysis.report import main

    assert main([str(sweep / "sweep"), "--out", str(tmp_path / "out")]) == 0
    episodes = pd.read_csv(tmp_path / "out" / "episodes.csv")
    parquet = pd.read_parquet(tmp_path / "out" / "episodes.parquet")
    job = sorted(p for p in (sweep / "sweep").iterdir() if p.is_dir() and not p.name.startswith("."))[0]
    summary = set(runs.summary_rows(job)[0])
    _, out, _ = listing(sweep, "--format", "csv")
    catalog = set(as_csv(out)[0])
    for name in ("learn.alpha", "mode.name", "scenario.n_robots", "targets.motion", "team.name"):
        assert name in episodes and name in parquet and name in summary, name
    assert "learn.alpha" in catalog
    assert "alpha" not in episodes and "alpha" not in summary and "mode" not in episodes
    assert sorted(episodes["learn.alpha"].unique()) == [0.1, 0.3, 0.5, 0.7]


def test_a_folder_holding_only_copies_of_a_jobs_files_is_no_job(sweep, tmp_path):
    """MLflow's artifact store holds copies of job.json and summary.csv: the catalog lists the jobs only."""
    root = tmp_path / "outputs"
    shutil.copytree(sweep / "sweep", root / "multirun")
    job = next(p for p in (root / "multirun").iterdir() if p.is_dir() and not p.name.startswith("."))
    (root / "mlartifacts" / "0" / "artifacts").mkdir(parents=True)
    for name in ("job.json", "summary.csv"):
        shutil.copy(job / name, root / "mlartifacts" / "0" / "artifacts" / name)
    _, out, _ = listing(root, "--format", "csv", "--columns", "job")
    assert len(as_csv(out)) == 4 and not any("mlartifacts" in r["job"] for r in as_csv(out))
