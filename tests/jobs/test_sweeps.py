"""Sweeps: presets compose to the paper's jobs, launchers run them, failures and kills are handled."""

import importlib.util
import json
import re
import signal
import subprocess
import sys
import time

import pytest
from hydra import compose, initialize_config_dir

from museum.config import CONF_DIR, TARGET_MOTIONS, from_dict, register_configs
from museum.files.layout import episode_path
from museum.logs.reader import read_summary
from museum.pipelines.paper import preset_jobs
from tests.conftest import run_module
from tests.faults import wait_for


def test_paper_presets_list_the_papers_jobs():
    jobs, cfg = preset_jobs("paper_simplest")
    assert len(jobs) == 14 and (cfg.episodes, cfg.steps) == (30, 20000)
    assert ("team=heterogeneous", "mode=sel10") in jobs and ("team=homogeneous", "mode=learn_nc") in jobs
    jobs, cfg = preset_jobs("paper_extended")
    assert len(jobs) == 16 and cfg.scenario.name == "extended" and cfg.scenario.arena == 6.0
    assert {j[0] for j in jobs} == {f"scenario.n_robots={n}" for n in (3, 6, 9, 12)}
    assert {j[1] for j in jobs} == {"mode=apf", "mode=all80", "mode=sel50", "mode=learn"}


def test_every_job_of_the_shipped_paper_presets_is_a_valid_config():
    """pipelines.paper skips its own check of every job when given no overrides; this is that check."""
    from museum.pipelines.paper import check_overrides, planned_episodes

    assert check_overrides([]) == planned_episodes() == 30 * (14 + 16)


@pytest.mark.parametrize(
    "arm, mode, ratio", [("all95", "all", 0.95), ("sel10", "selective", 0.1), ("learn_nc", "learn", None)]
)
def test_paper_arms_are_the_papers_parameters(arm, mode, ratio):
    from omegaconf import OmegaConf

    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = from_dict(OmegaConf.to_container(compose("config", overrides=[f"mode={arm}"]), resolve=True))
    assert cfg.mode.name == mode and getattr(cfg.mode, "ratio", None) == ratio
    if arm == "learn_nc":
        assert cfg.mode.coordination is False


def multirun(tmp_path, *args, timeout=240):
    return run_module("museum.run", "-m", f"hydra.sweep.dir={tmp_path}/sweep", "progress=false", *args,
                      cwd=tmp_path, timeout=timeout)  # fmt: skip


def test_a_failing_job_is_reported_while_the_others_finish(tmp_path):
    proc = multirun(tmp_path, "mode=all", "mode.ratio=0.5,1.5,0.8", "episodes=1", "steps=200")
    assert proc.returncode == 1
    status = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert [s["status"] for s in status.values()] == ["complete", "failed", "complete"]
    failed = status["1_mode.ratio=1.5,mode=all"]["error"]
    assert "mode.ratio=1.5" in failed
    assert "mode.ratio=1.5" in proc.stdout + proc.stderr


def test_joblib_launcher(tmp_path):
    proc = multirun(tmp_path, "launcher=joblib", "mode=apf,selective", "episodes=2", "steps=200")
    assert proc.returncode == 0, proc.stderr
    jobs = sorted(p.name for p in (tmp_path / "sweep").iterdir() if p.is_dir())
    assert jobs == ["0_mode=apf", "1_mode=selective"]
    assert (
        read_summary(tmp_path / "sweep" / jobs[1] / "episodes" / "ep_001.mcap")["row"]["mode"] == "selective"
    )


def _summary_is_last(proc) -> bool:
    """The sweep's summary line comes after every job's output (Ray forwards worker output late)."""
    lines = (proc.stdout + proc.stderr).strip().splitlines()
    at = max(i for i, line in enumerate(lines) if "jobs complete" in line)
    return not any("_run_job" in line or "episodes)" in line for line in lines[at + 1 :])


@pytest.mark.skipif(
    importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None,
    reason='the submitit launcher is an extra: pip install -e ".[slurm]"',
)
def test_submitit_local_launcher(tmp_path):
    """submitit's local executor: the code path of launcher=slurm, on this machine."""
    proc = multirun(tmp_path, "launcher=submitit_local", "mode=apf,selective", "episodes=2", "steps=200")
    assert proc.returncode == 0, proc.stderr
    status = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert [s["status"] for s in status.values()] == ["complete", "complete"]
    assert (
        read_summary(tmp_path / "sweep" / "1_mode=selective" / "episodes" / "ep_001.mcap")["row"]["mode"]
        == "selective"
    )


RAY = importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is None


@pytest.mark.slow
@pytest.mark.skipif(RAY, reason='the Ray launcher is an extra: pip install -e ".[ray]"')
def test_ray_launcher_on_a_local_ray(tmp_path):
    """address=local: a Ray of its own, even beside a running cluster (another test's, or the user's), which
    Ray would join otherwise and then refuse num_cpus."""
    proc = multirun(
        tmp_path,
        "launcher=ray",
        "hydra.launcher.ray.init.address=local",
        "+hydra.launcher.ray.init.num_cpus=2",
        "+hydra.launcher.ray.init.include_dashboard=false",
        "hydra.launcher.ray.init.object_store_memory=100000000",
        "mode=apf,learn",
        "episodes=1",
        "steps=200",
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "sweep").glob("*/episodes/ep_000.mcap"))) == 2
    assert _summary_is_last(proc)


@pytest.mark.slow
@pytest.mark.skipif(RAY, reason='the Ray launcher is an extra: pip install -e ".[ray]"')
def test_ray_launcher_on_an_existing_cluster(tmp_path):
    """`ray start --head`, then RAY_ADDRESS: the preset must not pass resource settings to ray.init, and one
    given by hand is one paragraph saying what to do.

    The cluster is this test's alone: its own temp dir (so Ray's "last cluster started" file, which a bare
    ray.init joins, stays untouched) and `--block`, stopped by its own SIGTERM -- `ray stop` would kill
    every Ray on the machine, a concurrent test's or the user's."""
    import os
    import shutil
    import socket
    import tempfile
    from pathlib import Path

    ray = str(Path(sys.executable).parent / "ray")
    with socket.socket() as s, socket.socket() as a:
        s.bind(("127.0.0.1", 0))
        a.bind(("", 0))
        port, agent_port = s.getsockname()[1], a.getsockname()[1]
    # a loopback cluster of this test's alone: without token authentication, which Ray 2.61 turns on for
    # local clusters by default (and then wants a token made and given to every node and client)
    env = {**os.environ, "RAY_ADDRESS": f"127.0.0.1:{port}", "RAY_AUTH_MODE": "disabled"}
    temp_dir = tempfile.mkdtemp(prefix="museum-ray-")  # short: Ray's socket paths must fit 107 characters
    # its agent off Ray's fixed default port (52365), which the local-Ray test's agent takes
    head = subprocess.Popen([ray, "start", "--head", "--block", f"--port={port}", "--num-cpus=2",
                             "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp_dir}",
                             f"--dashboard-agent-listen-port={agent_port}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip

    def listening() -> bool:
        with socket.socket() as s:
            return s.connect_ex(("127.0.0.1", port)) == 0

    try:
        wait_for(lambda: head.poll() is not None or listening(), 180)
        assert head.poll() is None, head.stderr.read()
        proc = run_module("museum.run", "-m", "launcher=ray", "mode=apf,learn", "episodes=2", "steps=2000",
                          f"hydra.sweep.dir={tmp_path}/sweep", "progress=false", cwd=tmp_path, timeout=600,
                          env=env)  # fmt: skip
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert (
            "existing" in proc.stdout + proc.stderr or "Connected to Ray cluster" in proc.stdout + proc.stderr
        )
        assert len(list((tmp_path / "sweep").glob("*/episodes/ep_001.mcap"))) == 2
        assert _summary_is_last(proc)
        refused = run_module("museum.run", "-m", "launcher=ray", "+hydra.launcher.ray.init.num_cpus=2",
                             "mode=apf", "episodes=1", "steps=200", f"hydra.sweep.dir={tmp_path}/refused",
                             "progress=false", cwd=tmp_path, timeout=300, env=env)  # fmt: skip
        assert refused.returncode == 1 and "Traceback" not in refused.stderr
        assert "museum.run: the ray launcher stopped the sweep: ValueError:" in refused.stderr
        assert "hydra.launcher.ray.init.address=local" in refused.stderr
    finally:
        head.terminate()
        head.communicate(timeout=120)
        shutil.rmtree(temp_dir, ignore_errors=True)


def test_sigterm_keeps_finished_episodes_and_resume_redoes_the_rest(tmp_path):
    args = [
        sys.executable,
        "-m",
        "museum.run",
        f"hydra.run.dir={tmp_path}/run",
        "progress=false",
        "workers=1",
        "mode=learn",
        "episodes=400",
        "steps=20000",
    ]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    episodes = tmp_path / "run" / "episodes"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(episodes.glob("ep_*.mcap"))) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)  # reads and closes the stderr pipe
    said = f"exit {proc.returncode}, stderr: {stderr[-3000:]}"  # what the run said, should an assert fail
    assert proc.returncode != 0, said
    done = sorted(episodes.glob("ep_*.mcap"))
    assert 3 <= len(done) < 400, said
    assert not list(episodes.glob(".*tmp*")), said  # no temporary file left behind
    for path in done:
        read_summary(path)  # every file that exists is complete
    assert (tmp_path / "run" / "job.json").is_file(), said
    assert json.loads((tmp_path / "run" / "job.json").read_text())["status"] == "interrupted"
    kept = {p.name: p.stat().st_mtime_ns for p in done}
    rerun = run_module(
        *args[2:-2], "episodes=" + str(len(done) + 2), "steps=20000", cwd=tmp_path, timeout=120
    )
    assert rerun.returncode == 0, rerun.stderr
    assert {p.name: p.stat().st_mtime_ns for p in done} == kept
    assert len(list(episodes.glob("ep_*.mcap"))) == len(done) + 2


def test_calibrate_summary_line_by_hand():
    from museum.pipelines.calibrate import summarise

    rows = [
        {"track_pct": 100.0, "waste_pct": 10.0, "weight_diff_level": 0, "tracker": -1},
        {"track_pct": 90.0, "waste_pct": 30.0, "weight_diff_level": 2, "tracker": 0},
        {"track_pct": 95.0, "waste_pct": 20.0, "weight_diff_level": 2, "tracker": 1},
        {"track_pct": 95.0, "waste_pct": 20.0, "weight_diff_level": 1, "tracker": 0},
    ]
    assert summarise(rows) == "track  95.0 waste  20.0 same 0.25 r0> 0.50 levels [1, 1, 2]"


def test_a_sweep_over_target_motion_models_and_modes(tmp_path):
    proc = multirun(tmp_path, f"targets={','.join(TARGET_MOTIONS)}", "mode=apf,learn", "episodes=1",
                    "steps=300", "workers=1")  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    logs = sorted((tmp_path / "sweep").glob("*/episodes/ep_000.mcap"))
    assert len(logs) == 2 * len(TARGET_MOTIONS)
    motions = {read_summary(p)["row"]["target_motion"] for p in logs}
    assert motions == set(TARGET_MOTIONS)


def test_extended_large_sweeps_the_density_scenario_and_the_report_draws_it(tmp_path):
    """experiment=extended_large: four team sizes at the extended scenario's density with n / 4 targets (its
    scenario files hold museum.config.density_scenario's numbers), drawn as Fig. 4 and Fig. 5 at scale."""
    from museum.analysis.load import load_rows
    from museum.analysis.report import build_report
    from museum.config import compose, density_scenario

    for n in (12, 24, 48, 96):
        cfg = compose([f"scenario=large{n}", "mode=apf"])
        assert cfg.scenario == density_scenario(n)
    r = run_module("museum.run", "-m", "experiment=extended_large", "mode=apf,learn", "episodes=1", "steps=200",
                   f"hydra.sweep.dir={tmp_path / 'large'}", timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    frame, problems = load_rows([tmp_path / "large"])
    assert not problems
    assert sorted(zip(frame["n_robots"], frame["n_targets"], frame["mode"], strict=True)) == sorted(
        (n, n // 4, m) for n in (12, 24, 48, 96) for m in ("apf", "learn")
    )
    build_report([tmp_path / "large"], tmp_path / "report")
    md = (tmp_path / "report" / "report.md").read_text()
    assert "(fig4_large_tracked.png)" in md and "(fig5_large_busy.png)" in md
    assert (
        "Fig. 4: with 3-12 robots" not in (tmp_path / "report" / "claims.md").read_text()
    )  # not the paper's runs


def test_the_paper_breakdown_sums_each_jobs_worker_seconds_by_hand(tmp_path):
    from museum.pipelines.paper import breakdown

    for preset, rows in (("simplest", "seconds,log_seconds\n1.5,0.25\n2.0,0.5\n"),
                         ("extended", "seconds,log_seconds\n4.0,1.0\n,\n")):  # fmt: skip
        (tmp_path / preset / "0_job").mkdir(parents=True)
        (tmp_path / preset / "0_job" / "summary.csv").write_text(rows)  # a kept episode has no seconds
    line = breakdown(tmp_path, {"checking every job's config": 3.04, "the simplest sweep": 9.96})
    assert line == ("wall time: checking every job's config 3.0 s, the simplest sweep 10.0 s; in the sweeps' "
                    "workers: simulation 7.5 s, logging 1.8 s (summed over workers)")  # fmt: skip


def test_a_job_times_the_logging_of_each_episode_apart_from_its_simulation(tmp_path, small_cfg):
    import csv

    from museum.jobs.job import run_job

    run_job(small_cfg("apf", steps=300), tmp_path / "job")
    with open(tmp_path / "job" / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and all(float(r["seconds"]) > 0 and float(r["log_seconds"]) > 0 for r in rows)


@pytest.mark.parametrize("launcher, started", [(None, [2]), ("launcher=joblib", [])])
def test_a_local_sweep_starts_its_workers_while_hydra_composes_the_jobs(monkeypatch, launcher, started):
    """The local launcher runs every job in this process, so the episode pool is started at the sweep's
    start, and each job's config is composed once; other launchers run jobs elsewhere and get neither. One
    worker per core, at most the episodes."""
    import museum.jobs.job
    import museum.run
    from museum.jobs import compose_once
    from museum.jobs.callbacks import SweepReport

    calls = []
    monkeypatch.setattr(museum.jobs.job, "start_pool_in_background", calls.append)
    monkeypatch.setattr(museum.run, "PIPELINE", False)
    monkeypatch.setattr(museum.jobs.job.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3})
    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        overrides = ["episodes=2", *([launcher] if launcher else [])]
        cfg = compose("config", overrides=overrides, return_hydra_config=True)
    try:
        SweepReport().on_multirun_start(cfg)
        assert calls == started
        assert museum.run.PIPELINE == bool(started)  # each job finishes the one before: only in this process
        assert compose_once.in_effect() == bool(started)  # other launchers compose in their own processes
    finally:
        compose_once.compose_every_time()


def _launch_lines_and_tables(output: str) -> list[str]:
    """'#k' for each of Hydra's launch lines and 'table k' for each job table, in the order printed."""
    order = []
    for line in output.splitlines():
        if m := re.search(r"\t#(\d+) : ", line):
            order.append(f"#{m.group(1)}")
        elif m := re.match(r".*/sweep/(\d+)_[^/]*$", line):
            order.append(f"table {m.group(1)}")
    return order


def test_a_local_sweep_queues_each_jobs_episodes_before_finishing_the_job_before(tmp_path):
    """On the local launcher a job returns once its episodes are queued, and the next job finishes it:
    the workers run episodes while Hydra composes. Each job's table comes after the next launch line,
    and the logs are byte for byte those of the same jobs run one at a time."""
    proc = multirun(tmp_path, "mode=apf,all,learn", "episodes=3", "steps=300", "workers=2")
    assert proc.returncode == 0, proc.stderr
    order = _launch_lines_and_tables(proc.stdout + proc.stderr)
    assert order == ["#0", "#1", "table 0", "#2", "table 1", "table 2"]
    status = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert [s["status"] for s in status.values()] == ["complete"] * 3
    for job in ("0_mode=apf", "2_mode=learn"):
        mode = job.split("=")[1]
        single = run_module("museum.run", f"hydra.run.dir={tmp_path}/{mode}", "progress=false", f"mode={mode}",
                            "episodes=3", "steps=300", "workers=2", cwd=tmp_path, timeout=240)  # fmt: skip
        assert single.returncode == 0, single.stderr
        for k in range(3):
            swept, alone = episode_path(tmp_path / "sweep" / job, k), episode_path(tmp_path / mode, k)
            assert swept.read_bytes() == alone.read_bytes()


def test_jobs_of_another_pool_size_finish_the_job_before_first(tmp_path):
    """The next job's pool would replace the one the job before still runs in (cancelling its episodes):
    that job is finished first."""
    proc = multirun(tmp_path, "mode=apf", "workers=2,3", "episodes=200", "steps=5000")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    status = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert [s["status"] for s in status.values()] == ["complete", "complete"]
    for job in (tmp_path / "sweep").glob("*_*"):
        if job.is_dir() and not job.name.startswith("."):
            assert json.loads((job / "job.json").read_text())["episodes"] == 200


def test_sigterm_mid_sweep_records_the_running_and_the_queued_job_and_resume_completes_both(tmp_path):
    """SIGTERM while job 1 waits for job 0 (both in the pool): both record the stop, every log there is
    complete, and the same command finishes both, keeping the logs already written."""
    args = [sys.executable, "-m", "museum.run", "-m", f"hydra.sweep.dir={tmp_path}/sweep", "progress=false",
            "mode=apf,all", "episodes=400", "steps=20000", "workers=2"]  # fmt: skip
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    first = tmp_path / "sweep" / "0_mode=apf" / "episodes"
    queued = tmp_path / "sweep" / "1_mode=all"
    deadline = time.time() + 120
    while time.time() < deadline and not (
        len(list(first.glob("ep_*.mcap"))) >= 3 and (queued / "episodes").is_dir()
    ):
        time.sleep(0.05)
    time.sleep(0.3)  # job 1 made its episodes dir in start_job, milliseconds before it waits for job 0
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode != 0
    for job in ("0_mode=apf", "1_mode=all"):
        info = json.loads((tmp_path / "sweep" / job / "job.json").read_text())
        assert info["status"] == "interrupted", job
        logs = sorted((tmp_path / "sweep" / job / "episodes").glob("ep_*.mcap"))
        assert info["complete"] == len(logs) < 400
        assert not list((tmp_path / "sweep" / job / "episodes").glob(".*tmp*"))
        for path in logs:
            read_summary(path)
    kept = {p: p.stat().st_mtime_ns for p in first.glob("ep_*.mcap")}
    rerun = run_module(*args[2:6], "mode=apf,all", "episodes=" + str(len(kept) + 2), "steps=20000", "workers=2",
                       cwd=tmp_path, timeout=240)  # fmt: skip
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert {p: p.stat().st_mtime_ns for p in kept} == kept
    for job in ("0_mode=apf", "1_mode=all"):
        assert json.loads((tmp_path / "sweep" / job / "job.json").read_text())["status"] == "complete"


def test_a_failure_finishing_the_job_before_is_recorded_against_that_job(tmp_path, monkeypatch):
    """The job before finishes while Hydra runs the next one: its failure (a full disk writing its summary)
    is recorded in its own failure file, not the current job's, and the sweep goes on."""
    import museum.run
    from museum.jobs.job import JobError

    class FailsToFinish:
        n_workers = 2
        cfg = None  # untracked

        def finish(self):
            raise JobError("No space left on device: summary.csv")

    before, current = tmp_path / "sweep" / "0_mode=apf", tmp_path / "sweep" / "1_mode=all"
    before.mkdir(parents=True)
    current.mkdir()
    monkeypatch.setattr(museum.run, "_RUNNING", [(FailsToFinish(), before, True)])
    assert museum.run.finish_running_job() is None
    assert museum.run._RUNNING == []
    error = json.loads(museum.run.failure_path(before).read_text())["error"]
    assert error == "JobError: No space left on device: summary.csv"
    assert not museum.run.failure_path(current).exists()


COUNTING_SWEEP = """
import atexit, sys
from hydra._internal.config_loader_impl import ConfigLoaderImpl
import museum.jobs.compose_once
composed = []
load = ConfigLoaderImpl.load_configuration
def counted(self, *args, **kwargs):
    composed.append(1)
    return load(self, *args, **kwargs)
ConfigLoaderImpl.load_configuration = counted
museum.jobs.compose_once.KEPT_AT_MOST = int(sys.argv.pop(1))
atexit.register(lambda: print(f"composed {len(composed)} times", flush=True))
from museum.run import cli
cli()
"""


def _counting_sweep(tmp_path, kept_at_most: int) -> int:
    """Composes of a 4-job local sweep (two pairs of identical jobs) into tmp_path/kept<kept_at_most>."""
    out = tmp_path / f"kept{kept_at_most}"
    proc = subprocess.run(
        [sys.executable, "-c", COUNTING_SWEEP, str(kept_at_most), "-m", f"hydra.sweep.dir={out}", "progress=false",
         "mode=apf,learn", "seed=3,3", "episodes=1", "steps=40", "workers=1"],
        cwd=tmp_path, capture_output=True, text=True, timeout=240, stdin=subprocess.DEVNULL,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return int(re.search(r"composed (\d+) times", proc.stdout).group(1))


def test_a_local_sweep_composes_each_job_once_and_the_same_as_hydra_does(tmp_path):
    """Hydra composes every job of a batch to check it, then again to launch it. museum.jobs.compose_once hands the
    check's config to the launch: 4 jobs compose 2 (Hydra's primary config) + 4 times, not 2 + 4 + 4; past
    the configs it keeps (2 here), jobs compose again. Every saved config and log is what Hydra alone gives."""
    assert _counting_sweep(tmp_path, 0) == 2 + 4 + 4  # nothing kept: Hydra's own count
    assert _counting_sweep(tmp_path, 2) == 2 + 4 + 2
    jobs = sorted(p.name for p in (tmp_path / "kept0").iterdir() if p.is_dir() and not p.name.startswith("."))
    assert len(jobs) == 4
    for job in jobs:
        alone, kept = tmp_path / "kept0" / job, tmp_path / "kept2" / job
        for name in ("config.yaml", "overrides.yaml", "hydra.yaml"):
            text = (alone / ".hydra" / name).read_text().replace(str(tmp_path / "kept0"), "SWEEP")
            assert (kept / ".hydra" / name).read_text().replace(str(tmp_path / "kept2"), "SWEEP") == text
        assert episode_path(kept, 0).read_bytes() == episode_path(alone, 0).read_bytes()


def test_the_hydra_internals_compose_once_replaces_are_the_ones_it_was_written_for():
    """museum.jobs.compose_once replaces two of Hydra's methods (one private, in hydra._internal): it saves 11%
    of the paper protocol (docs/performance.md). Should Hydra rename or reshape them, this fails first and
    says which, rather than a sweep composing twice or breaking."""
    import inspect

    import hydra
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.plugins.sweeper import Sweeper

    assert hydra.__version__.startswith("1.3."), hydra.__version__  # pyproject pins hydra-core to 1.3
    assert list(inspect.signature(ConfigLoaderImpl.load_sweep_config).parameters) == [
        "self", "master_config", "sweep_overrides"
    ]  # fmt: skip
    assert list(inspect.signature(Sweeper.validate_batch_is_legal).parameters) == ["self", "batch"]
