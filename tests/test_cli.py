"""The command line: a run writes its job dir; bad input is one clear message, no traceback."""

import re

import pytest

from museum.logs.reader import read_summary
from tests.conftest import run_module


def run_cli(tmp_path, *args):
    return run_module("museum.run", f"hydra.run.dir={tmp_path}/run", "progress=false", *args, cwd=tmp_path,
                      timeout=120)  # fmt: skip


def test_run_writes_logs_and_table(tmp_path):
    proc = run_cli(tmp_path, "mode=selective", "episodes=2", "steps=300", "workers=1")
    assert proc.returncode == 0, proc.stderr
    assert "waste_pct" in proc.stdout
    summary = read_summary(tmp_path / "run" / "episodes" / "ep_001.mcap")
    assert summary["row"]["mode"] == "selective" and summary["row"]["ratio"] == 0.5
    assert (tmp_path / "run" / "summary.csv").read_text().count("\n") == 3


@pytest.mark.parametrize(
    "override, needle",
    [
        ("mode=bogus", "bogus"),
        ("mode.ratio=1.5", "mode.ratio"),
        ("scenario.n_robots=0", "scenario.n_robots=0"),
        ("steps=abc", "abc"),
        ("episodes=-3", "episodes=-3"),
        ("seed=1.5", "1.5"),
        ("foo=1", "foo"),
        ("+foo=1", "foo"),
        ("mode=1", "mode=1 is not allowed: mode is a config group"),
        ("targets=nan", "targets=nan"),
        ("record=false", "record=False"),
        ("team=[1,2]", "team"),
        ("mode=learn,7", "mode=7"),
        ("resume=1", "resume=1 is not allowed; resume must be true or false"),
        ("progress=0", "progress=0"),
        ("mode.coordination=1", "mode.coordination=1"),
        ("learn.tracking_credit=1", "learn.tracking_credit"),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path, override, needle):
    extra = ["mode=all"] if override.startswith("mode.ratio") else []
    defaults = [d for d in ("episodes=1", "steps=10") if d.split("=")[0] != override.split("=")[0]]
    proc = run_cli(tmp_path, *extra, *defaults, override)
    assert proc.returncode != 0
    assert needle in proc.stderr + proc.stdout
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not (tmp_path / "run" / "episodes" / "ep_000.mcap").exists()


def test_flags_hydra_refuses_together_are_one_paragraph(tmp_path):
    proc = run_module("museum.run", "-m", "mode=learn,apf", "--cfg", "job", cwd=tmp_path, timeout=120)
    assert proc.returncode == 2 and "Only one of" in proc.stderr and "Traceback" not in proc.stderr


def test_multirun_over_all_modes(tmp_path):
    proc = run_module("museum.run", "-m", "mode=learn,apf,all,selective", "episodes=2", "steps=300",
                      f"hydra.sweep.dir={tmp_path}/sweep", "progress=false", cwd=tmp_path, timeout=180)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    jobs = sorted(p.name for p in (tmp_path / "sweep").iterdir() if p.is_dir())
    assert jobs == ["0_mode=learn", "1_mode=apf", "2_mode=all", "3_mode=selective"]
    for job in jobs:
        assert sorted(p.name for p in (tmp_path / "sweep" / job / "episodes").glob("ep_*")) == [
            "ep_000.mcap",
            "ep_001.mcap",
        ]


def test_resume_redoes_only_missing_episodes(tmp_path, small_cfg):
    from museum.jobs.job import episode_path, run_job

    cfg = small_cfg("apf", steps=300)
    cfg.episodes = 3
    run_job(cfg, tmp_path)
    kept = episode_path(tmp_path, 0).stat().st_mtime_ns
    episode_path(tmp_path, 1).unlink()
    log2 = episode_path(tmp_path, 2)
    log2.write_bytes(log2.read_bytes()[: log2.stat().st_size // 2])  # a damaged museum log: redone
    run_job(cfg, tmp_path)
    assert episode_path(tmp_path, 0).stat().st_mtime_ns == kept
    assert read_summary(episode_path(tmp_path, 1))["episode"] == 1
    assert read_summary(episode_path(tmp_path, 2))["episode"] == 2


def test_resume_never_overwrites_a_file_museum_did_not_write(tmp_path, small_cfg):
    from museum.jobs.job import JobError, episode_path, run_job

    cfg = small_cfg("apf", steps=300)
    run_job(cfg, tmp_path)
    episode_path(tmp_path, 1).write_bytes(b"someone else's notes")
    with pytest.raises(JobError, match="not a museum episode log"):
        run_job(cfg, tmp_path)
    assert episode_path(tmp_path, 1).read_bytes() == b"someone else's notes"


def raise_inside(module: str, err: Exception) -> Exception:
    """``err`` as raised by code of ``module`` (a launcher plugin's module name), with its traceback."""
    scope = {"__name__": module, "err": err}
    exec(compile("def start():\n    raise err\n", f"<{module}>", "exec"), scope)
    try:
        scope["start"]()
    except Exception as raised:
        return raised
    raise AssertionError("start() did not raise")


def test_a_launcher_that_fails_is_one_paragraph_naming_the_launcher_and_what_to_change():
    from museum.run import launcher_error_text

    err = raise_inside(
        "hydra_plugins.hydra_ray_launcher._launcher_util",
        ValueError("When connecting to an existing cluster, num_cpus and num_gpus must not be provided."),
    )
    text = launcher_error_text(err)
    assert text.startswith(
        "the ray launcher stopped the sweep: ValueError: When connecting to an existing cluster, "
        "num_cpus and num_gpus must not be provided. Ray joins the cluster at RAY_ADDRESS"
    )
    assert "hydra.launcher.ray.init.address=local" in text and "\n" not in text
    # Ray's ConnectionError is an OSError without an errno: the launcher's, not the disk's
    err = raise_inside(
        "hydra_plugins.hydra_ray_launcher._core", ConnectionError("Could not find any running Ray")
    )
    assert launcher_error_text(err).startswith("the ray launcher stopped the sweep: ConnectionError:")
    err = raise_inside(
        "hydra_plugins.hydra_submitit_launcher.submitit_launcher", RuntimeError("sbatch: not found")
    )
    assert launcher_error_text(err) == (
        "the submitit launcher stopped the sweep: RuntimeError: sbatch: not found. Its settings are "
        "under hydra.launcher (the launcher=... presets are in conf/launcher/); HYDRA_FULL_ERROR=1 shows the trace."
    )
    # not a launcher's: our own code, or a full disk met inside a plugin (the writable-dir message says that)
    assert launcher_error_text(raise_inside("museum.jobs.job", ValueError("x"))) is None
    full = OSError(28, "No space left on device", "/out/sweep.json")
    assert launcher_error_text(raise_inside("hydra_plugins.hydra_joblib_launcher._core", full)) is None


def test_far_more_workers_than_cores_is_refused(tmp_path, small_cfg):
    from museum.config import ConfigError
    from museum.jobs.job import run_job
    from museum.jobs.pools import cpu_count

    cfg = small_cfg("apf", steps=100)
    cfg.workers = 4 * cpu_count() + 1
    with pytest.raises(ConfigError, match=f"workers={4 * cpu_count() + 1} is more than {4 * cpu_count()}"):
        run_job(cfg, tmp_path / "job")
    assert not (tmp_path / "job").exists()


def test_a_job_whose_logs_would_not_fit_on_the_disk_is_refused_naming_both(tmp_path, small_cfg, monkeypatch):
    import shutil

    from museum.jobs.job import JobError, disk_estimate, run_job

    cfg = small_cfg("apf", steps=2000)
    cfg.episodes = 1000
    real = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real(p)._replace(free=disk_estimate(cfg) * 999))
    with pytest.raises(
        JobError, match=r"1,000 episodes would take up to about .* more than the .* free"
    ) as err:
        run_job(cfg, tmp_path / "job")
    assert "nothing was run or written" in str(err.value)
    assert not (tmp_path / "job" / "episodes").exists()
    cfg.episodes = 2  # what fits runs
    cfg.workers = 1
    run_job(cfg, tmp_path / "job")


def test_the_disk_estimate_bounds_a_real_log(tmp_path, small_cfg):
    from museum.jobs.job import disk_estimate, episode_path, run_job

    for mode in ("learn", "apf"):
        cfg = small_cfg(mode, steps=5000)
        cfg.workers, cfg.episodes = 1, 1
        run_job(cfg, tmp_path / mode)
        size = episode_path(tmp_path / mode, 0).stat().st_size
        assert size <= disk_estimate(cfg) <= 4 * size


@pytest.mark.parametrize("cap", ["0", "-5"])
def test_the_paper_pipeline_checks_cap_before_any_work(tmp_path, cap, capsys):
    from museum.pipelines.paper import main

    assert main(["--out", str(tmp_path / "p"), "--powered", "--cap", cap]) == 2
    assert f"--cap {cap} is not allowed" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


def test_a_single_run_is_named_by_its_overrides(tmp_path):
    proc = run_module("museum.run", "mode=learn", "learn.alpha=0.5", "episodes=1", "steps=50", "progress=false",
                      cwd=tmp_path, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    (day,) = (tmp_path / "outputs" / "runs").iterdir()
    (run,) = day.iterdir()
    assert re.fullmatch(r"\d\d-\d\d-\d\d_learn\.alpha=0\.5,mode=learn", run.name), run.name


@pytest.mark.parametrize(
    "override, module, extra",
    [
        ("launcher=ray", "hydra_plugins.hydra_ray_launcher", "ray"),
        ("launcher=submitit_local", "hydra_plugins.hydra_submitit_launcher", "slurm"),
        ("launcher=slurm", "hydra_plugins.hydra_submitit_launcher", "slurm"),
        ("tracking=mlflow", "mlflow", "mlflow"),
        ("launcher=joblib,ray", "hydra_plugins.hydra_ray_launcher", "ray"),  # one option of a sweep
    ],
)
def test_an_option_whose_extra_is_missing_names_the_extra_in_one_line(monkeypatch, override, module, extra):
    import importlib.util

    from museum.run import override_problem

    installed = importlib.util.find_spec(module.split(".")[0]) and importlib.util.find_spec(module)
    assert (override_problem([override, "mode=apf"]) is None) == bool(installed)  # installed: no problem
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == module else real(name, *a)
    )
    problem = override_problem(["-m", override, "mode=apf"])
    assert problem is not None and "\n" not in problem
    assert f"pip install 'museum[{extra}]'" in problem and override.split(",")[0].split("=")[0] in problem
    assert override_problem(["mode=apf"]) is None  # only when the option is chosen


def test_the_paper_pipeline_names_a_missing_extra_before_anything_runs(monkeypatch, tmp_path):
    import importlib.util

    from museum.pipelines.paper import PipelineError, check_overrides

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if "ray" in name else real(name, *a)
    )
    with pytest.raises(PipelineError, match=r"launcher=ray needs the optional dependency 'ray'"):
        check_overrides(["launcher=ray"])


def test_the_paper_pipeline_checks_each_preset_and_names_the_job_a_bad_override_breaks():
    """The presets are checked side by side: a value only the extended preset's jobs refuse (an arena too
    small for its 6 robots, not for the simplest scenario's 2) is found too, and named with its job; a value
    both refuse is named by the first preset's job, as checking them in turn would."""
    from museum.pipelines.paper import PipelineError, check_overrides

    with pytest.raises(PipelineError, match=r"scenario.arena=0.5 is too small .*\(paper_extended, job "):
        check_overrides(["scenario.arena=0.5"])
    with pytest.raises(PipelineError, match=r"learn.alpha=1.5 is out of range.*\(paper_simplest, job "):
        check_overrides(["learn.alpha=1.5"])
