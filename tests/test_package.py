"""museum as a package: a wheel that runs from anywhere, its console scripts, help and completion.

The wheel test builds the wheel, installs it (no dependencies) into a fresh venv whose dependencies come
from this test environment through a ``.pth`` line -- so nothing is downloaded, and the editable install
of the checkout is not visible there -- and runs every entry point from a folder outside the checkout.
"""

import json
import os
import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from museum.config import CONF_DIR
from tests.conftest import python_prints, run_module

ROOT = Path(__file__).resolve().parent.parent
USER_GROUPS = ("mode", "team", "scenario", "targets", "record", "model", "launcher", "experiment")


def seed_kernel_cache(checkout: Path, installed: Path) -> None:
    """Give the installed package the checkout's compiled kernel (numba's cache files), so the wheel's first
    run loads it instead of compiling it again for a minute. numba takes a cache entry when the source file
    has the stamp (mtime, size) it was compiled from, so each installed module that has entries gets its
    checkout twin's mtime; a module whose bytes differ keeps its own size and is compiled as a user's
    first run would. The stamp of the values the kernel was built with goes too (``museum.model.jit_cache``).
    What the wheel test checks (configs found, every entry point run) does not depend on where the
    compiled kernel came from."""
    import shutil

    cache = checkout / "__pycache__"
    tag = f"py{sys.version_info[0]}{sys.version_info[1]}"
    entries = [*cache.glob(f"*.{tag}.*nb*"), *cache.glob(f"*.values.{tag}.sha256")] if cache.is_dir() else []
    if not entries:
        return
    (installed / "__pycache__").mkdir(exist_ok=True)
    for entry in entries:
        shutil.copy2(entry, installed / "__pycache__" / entry.name)
    for module in {entry.name.split(".")[0] for entry in entries}:
        source, target = checkout / f"{module}.py", installed / f"{module}.py"
        if source.is_file() and target.is_file() and source.read_bytes() == target.read_bytes():
            stat = source.stat()
            os.utime(target, ns=(stat.st_atime_ns, stat.st_mtime_ns))


@pytest.fixture(scope="session")
def wheel_venv(tmp_path_factory, request):
    """The wheel installed into a venv, once per test run: under pytest-xdist the first worker that needs it
    builds it in the run's shared folder while the others wait on a lock, then all use it."""
    import fcntl

    worker = getattr(request.config, "workerinput", None)
    if worker is None:  # one process: a folder of this run's own
        return _wheel_venv(tmp_path_factory.mktemp("wheel"))
    shared = tmp_path_factory.getbasetemp().parent / "wheel"  # this run's folder, beside each worker's
    shared.mkdir(exist_ok=True)
    with open(shared / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if (shared / "ready").exists():
            return _wheel_paths(shared)
        built = _wheel_venv(shared)
        (shared / "ready").touch()
    return built


def _wheel_paths(tmp: Path) -> tuple[Path, Path]:
    """The venv the wheel is installed into, and a folder outside the checkout to run it from."""
    return tmp / "venv", tmp / "elsewhere"


def _wheel_venv(tmp: Path) -> tuple[Path, Path]:
    import shutil

    src = tmp / "src"  # a clean copy: pip builds in-tree, and a stale build/ would hide a missing file
    junk = shutil.ignore_patterns(
        ".venv", ".git", "build", "dist", "outputs", "*.egg-info", "__pycache__", ".*cache"
    )
    shutil.copytree(ROOT, src, symlinks=True, ignore=junk)
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(tmp / "dist")],
                   check=True, capture_output=True, cwd=tmp)  # fmt: skip
    wheel = next((tmp / "dist").glob("museum-*.whl"))
    venv, work = _wheel_paths(tmp)
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = Path(
        subprocess.run([str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                       check=True, capture_output=True, text=True).stdout.strip()
    )  # fmt: skip
    (site / "museum_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "--no-deps",
                    "-q", str(wheel)], check=True, capture_output=True)  # fmt: skip
    for cache in (ROOT / "museum").glob("**/__pycache__"):  # the kernel's subpackage, wherever it is
        package = cache.parent.relative_to(ROOT)
        seed_kernel_cache(ROOT / package, site / package)
    work.mkdir()
    return venv, work


def run(venv: Path, work: Path, script: str, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run([str(venv / "bin" / script), *args], cwd=work, capture_output=True, text=True,
                          timeout=300, env=env)  # fmt: skip


@pytest.mark.slow
def test_the_wheel_runs_every_entry_point_from_anywhere(wheel_venv):
    venv, work = wheel_venv
    where = run(
        venv, work, "python", "-c", "import museum, museum.config as c; print(museum.__file__, c.CONF_DIR)"
    )
    assert str(venv) in where.stdout and str(ROOT) not in where.stdout, where.stdout + where.stderr
    proc = run(venv, work, "museum-run", "episodes=1", "steps=200", "hydra.run.dir=run", "progress=false")
    assert proc.returncode == 0, proc.stderr
    # both presets, their APF jobs only: the entry point is what this tests
    paper = run(venv, work, "museum-paper", "--out", "paper", "episodes=1", "steps=50",
                "hydra.sweeper.params.mode=apf")  # fmt: skip
    assert paper.returncode == 0, paper.stderr[-2000:]
    assert (work / "paper" / "report" / "report.html").is_file()
    report = run(venv, work, "museum-report", "run", "--out", "report")
    assert report.returncode == 0 and (work / "report" / "report.md").is_file(), report.stderr
    replay = run(venv, work, "museum-replay", "run/episodes/ep_000.mcap", "--save", "ep.rrd")
    assert replay.returncode == 0 and (work / "ep.rrd").stat().st_size > 0, replay.stderr
    from museum.logs.reader import read_episode

    meta = read_episode(work / "run" / "episodes" / "ep_000.mcap").episode_meta
    assert meta["version"] == "0.1.0" and meta["git_commit"] == ""  # a wheel has no commit of its own


def test_a_checkout_records_its_commit_and_whether_it_was_dirty(tmp_path, small_cfg):
    from museum.jobs.job import episode_path, run_job
    from museum.logs.reader import read_episode

    cfg = small_cfg("apf", steps=100)
    cfg.episodes = 1
    run_job(cfg, tmp_path)
    meta = read_episode(episode_path(tmp_path, 0)).episode_meta
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert meta["git_commit"] == head and meta["git_dirty"] in ("true", "false")


def help_text() -> str:
    proc = run_module("museum.run", "--help")
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_help_lists_every_user_group_and_option_and_no_schema():
    text = help_text()
    assert "schema" not in text and "Traceback" not in text
    for group in USER_GROUPS:
        block = re.search(rf"^  {group} .*(?:\n {{4,}}\S.*)*", text, re.M)  # its line and continuations
        assert block, group
        block = block.group(0)
        for option in sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml")):
            assert re.search(rf"\b{re.escape(option)}\b", block), f"{group}={option} missing from --help"


def test_shell_completion_offers_the_options_of_a_group():
    env = {**os.environ, "COMP_LINE": "museum-run mode=", "COMP_POINT": "16"}
    out = run_module("museum.run", "-sc", "query=bash", env=env).stdout.split()
    assert {f"mode={p.stem}" for p in (CONF_DIR / "mode").glob("*.yaml")} <= set(out)


def test_console_scripts_are_declared():
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert {"museum-run", "museum-replay", "museum-report", "museum-paper"} <= set(scripts)
    assert json.dumps(scripts)  # each names a module:function that exists
    for target in scripts.values():
        module, func = target.split(":")
        assert callable(getattr(__import__(module, fromlist=[func]), func))


def test_planning_and_checking_jobs_never_loads_the_compiler():
    """A sweep's main process, the pipeline and the analysis plan, check and report jobs: importing
    what they use, and estimating a job's memory, loads neither numba nor the compiled kernel (0.3 s at
    each start, on the path before the first episode). Only running an episode does."""
    code = (
        "import sys\n"
        "import museum.jobs.job, museum.run, museum.jobs.callbacks, museum.logs.writer, museum.logs.reader\n"
        "import museum.analysis.load, museum.analysis.report, museum.pipelines.paper\n"
        "from museum.config import compose\n"
        "from museum.model.episode import memory_estimate\n"
        "memory_estimate(compose(['scenario=extended']), record=True)\n"
        "print(sorted(m for m in ('numba', 'museum.model.kernel', 'llvmlite') if m in sys.modules))\n"
        "from museum.model.episode import run_episode\n"
        "run_episode(compose(['steps=10']), 0)\n"
        "print('museum.model.kernel' in sys.modules)\n"
    )
    assert python_prints(code) == ["[]", "True"]


def test_the_reports_statistics_never_import_scipy_stats():
    """The claims' and tables' tests run on scipy.special (0.3 s to import): scipy.stats took 0.8-1.4 s,
    a fifth of a cold report."""
    code = (
        "import sys\n"
        "import museum.analysis.report as report\n"
        "from museum.analysis.claims import binomial_p, one_sample_p, welch_p\n"
        "from museum.analysis.stats import paired_t_test\n"
        "report._prepare_claims()\n"
        "ps = [welch_p([1, 2, 4], [2, 7, 9]), one_sample_p([1, 2, 4], 0.5), binomial_p(3, 10, 0.8),\n"
        "      paired_t_test([1, 2, 4], [2, 2, 9])]\n"
        "print(all(0 < p < 1 for p in ps), 'scipy.special' in sys.modules, 'scipy.stats' in sys.modules)\n"
    )
    assert python_prints(code) == ["True", "True", "False"]


@pytest.mark.skipif(
    not (Path(sys.prefix) / ".installed").exists(), reason="the venv was not made by `make setup`"
)
def test_make_setup_leaves_bytecode_for_what_every_process_imports():
    """Where PYTHONDONTWRITEBYTECODE is set (as on this machine), a module without a .pyc is compiled from
    source in every process that imports it: numba alone cost 2.1 s per start, not 0.5 s. pip compiles at
    install by default; uv only with --compile-bytecode, which `make setup` passes."""
    import importlib.util

    missing = []
    for name in ("numba", "numpy", "scipy.special", "pandas", "matplotlib.pyplot", "hydra", "mcap.reader"):
        origin = importlib.util.find_spec(name).origin
        if not Path(importlib.util.cache_from_source(origin)).is_file():
            missing.append(name)
    assert not missing, f"no bytecode for {missing}: reinstall with `make clean setup`"


@pytest.mark.slow
def test_the_wheel_installs_no_generic_top_level_names(wheel_venv):
    """analysis/ and pipelines/ install as museum.analysis and museum.pipelines: site-packages gets museum
    and its metadata only, so no other package named analysis or pipelines is shadowed."""
    venv, work = wheel_venv
    site = run(venv, work, "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout
    names = {p.name for p in Path(site.strip()).iterdir()} - {"museum_test_deps.pth", "__pycache__"}
    assert {n for n in names if not n.startswith("museum")} <= {"_virtualenv.py", "_virtualenv.pth"}, names
    top = run(
        venv,
        work,
        "python",
        "-c",
        "import importlib.util as u; print(u.find_spec('analysis'), u.find_spec('pipelines'))",
    )
    assert top.stdout.split() == ["None", "None"], top.stdout + top.stderr


@pytest.mark.slow
def test_the_wheel_carries_its_licence(wheel_venv):
    venv, work = wheel_venv
    code = ("from importlib.metadata import files, metadata\n"
            "print('License :: OSI Approved :: BSD License' in metadata('museum').get_all('Classifier'))\n"
            "print(any(f.name == 'LICENSE' and 'BSD 3-Clause' in f.read_text() for f in files('museum')))\n")  # fmt: skip
    proc = run(venv, work, "python", "-c", code)
    assert proc.stdout.split() == ["True", "True"], proc.stdout + proc.stderr


def test_help_alone_is_printed_without_hydra_and_is_hydras_text():
    """``museum-run --help`` alone skips Hydra's composition (2 s of a 2.5 s --help): the same text Hydra
    renders for ``--help`` with an override, byte for byte."""
    quick = run_module("museum.run", "--help")
    hydras = run_module("museum.run", "--help", "seed=0")
    assert quick.returncode == hydras.returncode == 0, quick.stderr + hydras.stderr
    assert quick.stdout == hydras.stdout and "Config groups" in quick.stdout and "$$" not in quick.stdout


def test_warm_loads_the_simulator_and_the_envs_entry_points_and_runs_nothing(tmp_path):
    """``museum-run --warm`` (the set-up's last step) loads the kernel and the env's entry points, from the
    cache this suite's start left, says so in one line, and neither composes a config nor writes a run."""
    code = (
        "import sys; sys.argv = ['museum-run', '--warm']; from museum.run import cli; cli(); "
        "from hydra.core.global_hydra import GlobalHydra; "
        "print(sorted(m for m in ('museum.jobs.warm', 'museum.env') if m in sys.modules), "
        "GlobalHydra.instance().is_initialized())"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    line, loaded = proc.stdout.splitlines()
    assert line.startswith("museum-run --warm: the simulator is in numba's cache (")
    assert loaded == "['museum.env', 'museum.jobs.warm'] False"  # and Hydra never set up to compose
    assert not any(tmp_path.iterdir())  # no outputs/ run dir
