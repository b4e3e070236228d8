"""``python -m tests.faults [-k TEXT] [--list]`` (from a checkout; `make faults`): museum's promises under faults,
one line per case.

Every case does to museum what a user, a machine or a signal would -- with real processes, real
signals and real mounts (a full or read-only disk is a tmpfs or a read-only bind mount; those cases need
root and are skipped elsewhere) -- and checks what docs/reliability.md promises. ``tests/test_faults.py``
runs the same cases under pytest. Each case: ``case``, ``item`` (the numbered item of the reliability
issue it covers), ``expected`` and ``observed``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

RUN = "museum.run"
# a paper pipeline of 6 one-episode APF jobs (both presets' other axes), ~6 s; the cases that use it are
# about the pipeline's folder, which the modes do not change
TINY = ("episodes=1", "steps=50", "hydra.sweeper.params.mode=apf")


@dataclass
class Case:
    name: str
    item: int
    expected: str
    run: Callable[[Path], tuple[bool | None, str]]  # scratch dir -> (held? None = skipped, observed)
    timed: bool = False
    """the case holds museum to a deadline (a stop within 1 s): the test suite runs it on a quiet machine"""


CASES: list[Case] = []


def case(item: int, expected: str, timed: bool = False):
    """Register a case: the function takes a scratch dir and returns (held, observed)."""

    def register(fn):
        CASES.append(Case(fn.__name__, item, expected, fn, timed))
        return fn

    return register


# --- helpers ----------------------------------------------------------------------------------------


def run_module(module: str, *args, cwd: Path | None = None, timeout: float = 180, env: dict | None = None):
    """Run ``python -m module args`` to completion, output captured as text (``env`` is added to this
    process's environment): the one way the fault cases and the tests call a command line."""
    return subprocess.run(
        [sys.executable, "-m", module, *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
        stdin=subprocess.DEVNULL,
    )


def start(module: str, *args: str, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", module, *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        **kw,
    )


def run_cmd(*args: str) -> tuple[str, ...]:
    return (f"hydra.run.dir={args[0]}", "progress=false", *args[1:])


def output(proc) -> str:
    return (proc.stdout or "") + (proc.stderr or "")


def clean(proc) -> bool:
    return "Traceback" not in output(proc)


def summary_of(proc) -> str:
    """Exit status and the first line of stderr, for 'observed'."""
    err = (proc.stderr or "").strip().splitlines()
    first = err[-1] if err and "Traceback" not in proc.stderr else ("TRACEBACK " + err[-1] if err else "")
    return f"exit {proc.returncode}: {first[:160]}"


def children(pid: int) -> list[int]:
    """Direct child processes of ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def pool_workers(pid: int) -> list[int]:
    """The episode workers of job process ``pid``: the children of its forkserver (museum.jobs.pools), or its
    own children other than multiprocessing's helpers when the workers were forked directly."""
    kids = children(pid)
    servers = [c for c in kids if "forkserver" in cmdline(c)]
    if servers:
        return [w for server in servers for w in children(server)]
    return [c for c in kids if "resource_tracker" not in cmdline(c)]


def descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        for c in children(todo.pop()):
            out.append(c)
            todo.append(c)
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for(condition: Callable[[], bool], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file below ``folder`` with its size and mtime (to show nothing was touched); a folder's lock
    is left out: every writer that tries the folder takes it, if only to be refused."""
    from museum.files.folder_lock import LOCK_FILE

    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and ".hydra" not in p.parts and p.name != LOCK_FILE
    }


@contextlib.contextmanager
def mounted(target: Path, *options: str) -> Iterator[bool]:
    """Mount a tmpfs (``-t tmpfs -o size=...``) or a bind mount on ``target``; yields False if this
    machine does not let us (not root, no mount namespace), so the case is skipped."""
    target.mkdir(parents=True, exist_ok=True)
    ok = (
        os.geteuid() == 0
        and subprocess.run(["mount", *options, str(target)], capture_output=True).returncode == 0
    )
    try:
        yield ok
    finally:
        if ok:
            subprocess.run(["umount", "-l", str(target)], capture_output=True)


def read_only(folder: Path):
    """``folder`` bind-mounted onto itself read-only (as root, chmod does not stop writes)."""
    return mounted(folder, "--bind", "-o", "ro", str(folder))


def job(tmp: Path, name: str, *overrides: str) -> Path:
    """A small complete job dir made through the command line; its three episodes in the job's own process
    (workers=1, which is not part of the identity: a resume with the default pool compares equal), cheaper
    than starting a pool for them."""
    d = tmp / name
    proc = run_module(RUN, *run_cmd(str(d), "episodes=3", "steps=500", "workers=1", *overrides), cwd=tmp)
    if proc.returncode != 0:
        raise RuntimeError(f"could not make job {name}: {summary_of(proc)}")
    return d


def report(tmp: Path, *dirs: Path, out: str = "report"):
    return run_module("museum.analysis.report", *map(str, dirs), "--out", str(tmp / out), cwd=tmp)


# --- 1. --fresh deletes only what museum wrote ---------------------------------------------------------


def _fresh_with_bad_override(tmp: Path, inside: str, ours: bool):
    """``paper --fresh mode=bogus`` on D, a folder museum's pipeline made, holding the file ``inside`` (recorded
    as museum's when ``ours``). Returns the run and whether that file is still there."""
    from museum.files.written import record

    (tmp / "D" / inside).parent.mkdir(parents=True)
    (tmp / "D" / ".museum-paper").write_text("{}")
    (tmp / "D" / inside).write_text("x")
    if ours:  # as museum records what it writes (museum.files.written)
        record(tmp / "D", ".museum-paper", f"{Path(inside).parent}/")
        record((tmp / "D" / inside).parent, Path(inside).name)
    proc = run_module("museum.pipelines.paper", "--out", "D", "--fresh", "mode=bogus", cwd=tmp)
    return proc, (tmp / "D" / inside).is_file()


@case(1, "paper --fresh with a bad override on a folder of museum's: exit 2, nothing deleted")
def fresh_with_bad_override_keeps_files(tmp: Path):
    proc, kept = _fresh_with_bad_override(tmp, "report/report.md", ours=True)  # --fresh would delete it
    return proc.returncode == 2 and kept and clean(
        proc
    ) and "bogus" in proc.stderr, f"{summary_of(proc)}; report.md kept: {kept}"


@case(1, "paper --fresh on a folder with a user's file, and a bad override: refused at once, naming the file")
def fresh_refuses_a_users_file_before_composing_any_job(tmp: Path):
    proc, kept = _fresh_with_bad_override(tmp, "notes/a.txt", ours=False)
    named = "D/notes" in proc.stderr and "bogus" not in proc.stderr  # the jobs were not composed
    return proc.returncode == 2 and kept and named and clean(proc), f"{summary_of(proc)}; a.txt kept: {kept}"


@case(1, "paper --fresh on a folder museum did not make: refused, nothing deleted")
def fresh_refuses_a_foreign_folder(tmp: Path):
    (tmp / "notes.txt").write_text("mine")
    proc = run_module("museum.pipelines.paper", "--out", ".", "--fresh", *TINY, cwd=tmp)
    kept = (tmp / "notes.txt").is_file()
    return proc.returncode == 2 and kept and clean(
        proc
    ), f"--out . : {summary_of(proc)}; notes.txt kept: {kept}"


@case(
    1,
    "paper into an --out with ',' and \"'\": runs; --fresh refuses while a file museum did not write is inside "
    "(even one named like a log), then cleans",
)
def fresh_deletes_only_museum_files(tmp: Path):
    out = tmp / "pa,per's"
    first = run_module("museum.pipelines.paper", "--out", str(out), *TINY, cwd=tmp)
    if first.returncode != 0 or not (out / "report" / "report.html").is_file():
        return False, f"first run: {summary_of(first)}"
    mine = next(out.glob("simplest/*/episodes")) / "my_notes.txt"
    mine.write_text("mine")
    before = snapshot(out)
    refused = run_module("museum.pipelines.paper", "--out", str(out), "--fresh", *TINY, cwd=tmp)
    untouched = snapshot(out) == before
    mine.unlink()
    named_like_ours = next(out.glob("simplest/*/episodes")) / "ep_007.mcap"
    named_like_ours.write_bytes(b"a user's file")  # a name museum writes, but not written by museum
    also_refused = run_module("museum.pipelines.paper", "--out", str(out), "--fresh", *TINY, cwd=tmp)
    kept = named_like_ours.read_bytes() == b"a user's file"
    named_like_ours.unlink()
    fresh = run_module("museum.pipelines.paper", "--out", str(out), "--fresh", *TINY, cwd=tmp)
    held = (
        refused.returncode == 2 and "my_notes.txt" in refused.stderr and untouched
        and also_refused.returncode == 2 and "ep_007.mcap" in also_refused.stderr and kept
        and fresh.returncode == 0 and (out / "report" / "report.html").is_file()
    )  # fmt: skip
    return (
        held,
        f"refused: {summary_of(refused)}; files untouched: {untouched}; a file named like a log refused: "
        f"{also_refused.returncode}, kept: {kept}; then --fresh exit {fresh.returncode}",
    )


# --- 2. resume only for the same configuration ---------------------------------------------------------


def _resume_refused(tmp: Path, *overrides: str, needles: tuple[str, ...]):
    d = job(tmp, "D")
    before = snapshot(d)
    proc = run_module(RUN, *run_cmd(str(d), "episodes=3", "steps=500", *overrides), cwd=tmp)
    same = snapshot(d) == before
    named = all(n in proc.stderr for n in needles)
    return proc.returncode == 1 and clean(
        proc
    ) and same and named, f"{summary_of(proc)}; files unchanged: {same}"


@case(2, "resume with other learn.alpha, sense_radius: exit 1 naming both, nothing written")
def resume_refuses_other_parameters(tmp: Path):
    return _resume_refused(tmp, "learn.alpha=0.9", "scenario.sense_radius=1.4",
                           needles=("learn.alpha", "scenario.sense_radius"))  # fmt: skip


@case(2, "resume with other mode and team size: exit 1, no traceback, nothing written")
def resume_refuses_other_mode_and_team(tmp: Path):
    return _resume_refused(tmp, "mode=apf", "scenario.n_robots=5", needles=("mode.name", "scenario.n_robots"))


@case(2, "resume with other steps: exit 1 naming steps")
def resume_refuses_other_steps(tmp: Path):
    d = job(tmp, "D")
    before = snapshot(d)
    proc = run_module(RUN, *run_cmd(str(d), "episodes=3", "steps=700"), cwd=tmp)
    return proc.returncode == 1 and "steps 500 -> 700" in proc.stderr and snapshot(d) == before, summary_of(
        proc
    )


@case(2, "fewer episodes on resume: summary and job.json count only those")
def resume_with_fewer_episodes_counts_those(tmp: Path):
    d = job(tmp, "D")
    proc = run_module(RUN, *run_cmd(str(d), "episodes=2", "steps=500"), cwd=tmp)
    rows = (d / "summary.csv").read_text().strip().count("\n")
    info = json.loads((d / "job.json").read_text())
    held = proc.returncode == 0 and rows == 2 and info["episodes"] == 2 and info["simulated"] == 0
    return (
        held,
        f"exit {proc.returncode}; summary rows {rows}; job.json episodes {info['episodes']}, simulated {info['simulated']}",
    )


@case(2, "resume=false with another config: redoes every episode, removes its other logs")
def resume_false_redoes_with_the_new_config(tmp: Path):
    from museum.logs.reader import read_summary

    d = job(tmp, "D")
    proc = run_module(
        RUN, *run_cmd(str(d), "episodes=2", "steps=500", "learn.alpha=0.9", "resume=false"), cwd=tmp
    )
    logs = sorted((d / "episodes").glob("ep_*.mcap"))
    alphas = {read_summary(p)["identity"]["learn.alpha"] for p in logs}
    return proc.returncode == 0 and len(logs) == 2 and alphas == {
        0.9
    }, f"exit {proc.returncode}; logs {len(logs)}, alpha {alphas}"


@case(2, "report of one arm from two configurations: not pooled, listed under Problems")
def report_refuses_to_pool_configurations(tmp: Path):
    a = job(tmp, "A")
    b = job(tmp, "B", "learn.alpha=0.9")
    c = job(tmp, "C", "mode=apf")
    proc = report(tmp, a, b, c)
    md = (tmp / "report" / "report.md").read_text() if (tmp / "report" / "report.md").exists() else ""
    problems = md.split("## Problems")[-1]
    # the paper's cells: the mixed arm is gone, the clean one stays (the per-configuration table lists each)
    per_arm = md.split("## Per arm")[-1].split("\n## ")[0]
    held = proc.returncode == 0 and "not pooled" in problems and "learn.alpha" in problems
    held = held and "| learn " not in per_arm and "| apf " in per_arm
    return held, f"exit {proc.returncode}; problems: {' '.join(problems.split())[:150]}"


# --- 3. a dead worker ---------------------------------------------------------------------------------


@case(3, "kill -9 of one pool worker mid-sweep: the pool is replaced, every job completes")
def dead_worker_is_replaced(tmp: Path):
    sweep = tmp / "sweep"
    proc = start(RUN, "-m", "mode=apf,all,selective,learn", "episodes=8", "steps=150000", "workers=2",
                 f"hydra.sweep.dir={sweep}", "progress=false", cwd=tmp)  # fmt: skip
    if not wait_for(
        lambda: len(pool_workers(proc.pid)) >= 2 and any(sweep.glob("0_*/episodes/ep_*.mcap")), 90
    ):
        proc.kill()
        return False, "the sweep's workers never started"
    victim = pool_workers(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    out, err = proc.communicate(timeout=240)
    status = json.loads((sweep / "sweep.json").read_text()) if (sweep / "sweep.json").exists() else {}
    counts = [len(list((sweep / j / "episodes").glob("ep_*.mcap"))) for j in status]
    held = (
        proc.returncode == 0 and len(status) == 4 and all(s["status"] == "complete" for s in status.values())
    )
    held = held and counts == [8, 8, 8, 8] and "Traceback" not in err
    return (
        held,
        f"killed worker {victim}; exit {proc.returncode}; jobs {[s['status'] for s in status.values()]}; logs {counts}",
    )


# --- 4. orphans and stale temp files -------------------------------------------------------------------


@case(
    4,
    "kill -9 of museum.run: its workers, forkserver and helpers exit within 2 s; its stdout closes",
    timed=True,
)
def workers_exit_with_their_parent(tmp: Path):
    proc = start(
        RUN, *run_cmd(str(tmp / "D"), "workers=2", "episodes=20", "steps=50000000", "record=none"), cwd=tmp
    )
    if not wait_for(lambda: len(pool_workers(proc.pid)) >= 2, 60):
        proc.kill()
        return False, "workers never started"
    workers = descendants(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    gone = wait_for(lambda: not any(alive(w) for w in workers), 2.0)
    start_read = time.monotonic()
    proc.communicate(timeout=10)  # EOF only once no worker holds the pipe (what made `| tee` hang)
    return (
        gone,
        f"{len(workers)} worker processes gone: {gone}; stdout closed after {time.monotonic() - start_read:.1f} s",
    )


@case(4, "kill -9 of pipelines.paper: its child run and the run's workers exit within 3 s", timed=True)
def pipeline_child_exits_with_the_pipeline(tmp: Path):
    proc = start(
        "museum.pipelines.paper", "--out", "P", "episodes=4", "steps=50000000", "record=none", cwd=tmp
    )

    def run_started() -> bool:
        return any(len(pool_workers(c)) >= 1 for c in children(proc.pid))

    if not wait_for(run_started, 90):
        proc.kill()
        return False, "the child run never started"
    family = descendants(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    gone = wait_for(lambda: not any(alive(p) for p in family), 3.0)
    proc.communicate(timeout=10)
    return gone, f"{len(family)} descendants gone within 3 s: {gone}"


@case(4, "temp files of killed writers are removed on the job's next run; a live writer's kept")
def stale_temp_files_are_removed(tmp: Path):
    d = tmp / "D"
    (d / "episodes").mkdir(parents=True)
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = [d / "episodes" / f".ep_000.mcap.tmp{dead.pid}", d / f".summary.csv.tmp{dead.pid}"]
    live = d / "episodes" / f".ep_001.mcap.tmp{os.getpid()}"
    for p in (*stale, live):
        p.write_bytes(b"half")
    proc = run_module(RUN, *run_cmd(str(d), "episodes=2", "steps=200"), cwd=tmp)
    held = proc.returncode == 0 and not any(p.exists() for p in stale) and live.exists()
    return (
        held,
        f"exit {proc.returncode}; stale removed: {not any(p.exists() for p in stale)}; live kept: {live.exists()}",
    )


# --- 5. signals stop within a second ---------------------------------------------------------------------


def _stop_time(tmp: Path, sig: int, *overrides: str) -> tuple[subprocess.Popen, float, str, Path]:
    d = tmp / "D"
    proc = start(RUN, *run_cmd(str(d), *overrides), cwd=tmp, start_new_session=True)
    wait_for(lambda: (d / "episodes").is_dir(), 60)
    time.sleep(1.5)  # well inside the first episode
    t0 = time.monotonic()
    os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)  # Ctrl-C reaches the group
    _, err = proc.communicate(timeout=60)
    return proc, time.monotonic() - t0, err, d


@case(
    5,
    "SIGTERM mid-episode (workers=1, 5e8 steps): stops within 1 s, no traceback, job.json interrupted",
    timed=True,
)
def sigterm_stops_mid_episode(tmp: Path):
    proc, took, err, d = _stop_time(tmp, signal.SIGTERM, "workers=1", "steps=500000000", "record=none")
    info = json.loads((d / "job.json").read_text()) if (d / "job.json").exists() else {}
    held = took < 1.0 and "Traceback" not in err and info.get("status") == "interrupted"
    return held, f"stopped in {took:.2f} s, exit {proc.returncode}, job.json {info.get('status')}"


@case(
    5,
    "Ctrl-C (SIGINT to the process group) mid-episode with 2 workers: stops within 1 s, no traceback",
    timed=True,
)
def ctrl_c_stops_a_pool_mid_episode(tmp: Path):
    proc, took, err, _ = _stop_time(
        tmp, signal.SIGINT, "workers=2", "episodes=4", "steps=500000000", "record=none"
    )
    return took < 1.0 and "Traceback" not in err, f"stopped in {took:.2f} s, exit {proc.returncode}"


@case(5, "SIGTERM while logging: job.json counts exactly the complete logs on disk, no temp file left")
def sigterm_counts_complete_logs(tmp: Path):
    from museum.logs.reader import read_summary

    d = tmp / "D"
    proc = start(RUN, *run_cmd(str(d), "workers=2", "episodes=400", "steps=20000"), cwd=tmp)
    wait_for(lambda: len(list((d / "episodes").glob("ep_*.mcap"))) >= 3, 120)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    logs = sorted((d / "episodes").glob("ep_*.mcap"))
    for p in logs:
        read_summary(p)
    info = json.loads((d / "job.json").read_text())
    temps = list((d / "episodes").glob(".*tmp*"))
    held = info["complete"] == len(logs) and not temps and "Traceback" not in err
    return held, f"job.json complete {info['complete']}, logs on disk {len(logs)}, temp files {len(temps)}"


# --- 6. the report on any valid logs ---------------------------------------------------------------------


REPORT_INPUTS = {
    "selective_heterogeneous": ("mode=selective", "mode.ratio=0.1", "team=heterogeneous"),
    "apf_only": ("mode=apf",),
    "extended_all_only": ("scenario=extended", "scenario.n_robots=3", "mode=all"),
    "one_robot_learn": ("scenario.n_robots=1", "mode=learn"),
    "one_robot_apf": ("scenario.n_robots=1", "mode=apf"),
    "learn_without_coordination": ("mode=learn_nc",),
    "extended_learn_only": ("scenario=extended", "scenario.n_robots=3", "mode=learn"),
}


def _report_case(overrides: tuple[str, ...]):
    def run(tmp: Path):
        d = job(tmp, "D", *overrides)
        proc = report(tmp, d)
        out = tmp / "report"
        md = (out / "report.md").read_text() if (out / "report.md").exists() else ""
        held = proc.returncode == 0 and clean(proc) and (out / "report.html").is_file() and "## Missing" in md
        missing = (
            md.split("## Missing")[-1].split("## Problems")[0].strip().count("\n- ") + 1
            if "## Missing" in md
            else 0
        )
        return (
            held,
            f"{summary_of(proc)}; report.html: {(out / 'report.html').is_file()}; {missing} items under Missing",
        )

    return run


for _name, _overrides in REPORT_INPUTS.items():
    CASES.append(Case(f"report_on_{_name}", 6, f"report of {' '.join(_overrides)}: built, the rest under Missing",
                      _report_case(_overrides)))  # fmt: skip


# --- 7. anything odd on disk ---------------------------------------------------------------------------


def _foreign_mcap(path: Path, profile: str = "") -> None:
    from mcap.writer import Writer

    with open(path, "wb") as stream:
        w = Writer(stream)
        w.start(profile=profile, library="another tool")
        schema = w.register_schema("x", "jsonschema", b"{}")
        w.add_message(w.register_channel("/x", "json", schema), 0, b"{}", 0)
        w.finish()


def _bad_yaml_log(good: Path, path: Path) -> None:
    """A museum log whose config metadata is not YAML (re-written from a good one)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(good, "rb") as src, open(path, "wb") as dst:
        reader = make_reader(src)
        w = Writer(dst)
        w.start(profile="museum", library="museum")
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        w.add_metadata("config", {"yaml": "scenario: [unclosed\n  - : :"})
        w.add_metadata("episode", meta["episode"])
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id]
                )
            w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        w.finish()


@case(
    7,
    "report over a broken link, a dir, another tool's MCAP, bad YAML and a corrupt cache: all listed, rest used",
)
def report_lists_odd_entries(tmp: Path):
    d = job(tmp, "D")
    eps = d / "episodes"
    (eps / "ep_009.mcap").symlink_to(tmp / "nowhere.mcap")
    (eps / "ep_010.mcap").mkdir()
    _foreign_mcap(eps / "ep_011.mcap")
    _bad_yaml_log(eps / "ep_000.mcap", eps / "ep_012.mcap")
    (eps / ".museum_rows.json").write_text("{not json")
    proc = report(tmp, d)
    md = (tmp / "report" / "report.md").read_text() if (tmp / "report" / "report.md").exists() else ""
    problems = md.split("## Problems")[-1]
    named = all(f"ep_{k:03d}.mcap" in problems for k in (9, 10, 11, 12))
    held = proc.returncode == 0 and clean(proc) and named and "\n3 episodes from 1 jobs." in md
    return held, f"{summary_of(proc)}; 4 odd entries under Problems: {named}"


@case(7, "row caches of the wrong shape are ignored and rebuilt")
def odd_row_caches_are_rebuilt(tmp: Path):
    d = job(tmp, "D")
    seen = []
    for content in ("[1, 2]", '{"ep_000.mcap": 5}', '{"ep_000.mcap": {"size": "x", "row": 3}}', "null"):
        (d / "episodes" / ".museum_rows.json").write_text(content)
        proc = report(tmp, d)
        cache = json.loads((d / "episodes" / ".museum_rows.json").read_text())
        seen.append(
            proc.returncode == 0
            and clean(proc)
            and sorted(cache) == ["ep_000.mcap", "ep_001.mcap", "ep_002.mcap"]
        )
    return all(seen), f"4 odd caches, report built and cache rebuilt: {seen}"


@case(7, "a seed beyond int64 (2**64 + 5): runs, and CSV and parquet hold it exactly")
def huge_seed_fits_every_output(tmp: Path):
    import pandas as pd

    seed = 2**64 + 5
    d = job(tmp, "D", f"seed={seed}")
    proc = report(tmp, d)
    got = set(pd.read_parquet(tmp / "report" / "episodes.parquet")["seed"]) if proc.returncode == 0 else set()
    csv = (
        set(pd.read_csv(tmp / "report" / "episodes.csv", dtype={"seed": str})["seed"])
        if proc.returncode == 0
        else set()
    )
    return got == {str(seed)} == csv, f"{summary_of(proc)}; parquet seeds {got}"


@case(7, "resume over a directory named ep_000.mcap: exit 1 with a clear message, the directory kept")
def resume_over_a_directory_named_like_a_log(tmp: Path):
    d = tmp / "D"
    (d / "episodes" / "ep_000.mcap").mkdir(parents=True)
    proc = run_module(RUN, *run_cmd(str(d), "episodes=2", "steps=200"), cwd=tmp)
    held = (
        proc.returncode == 1
        and clean(proc)
        and "ep_000.mcap" in proc.stderr
        and (d / "episodes" / "ep_000.mcap").is_dir()
    )
    return held, summary_of(proc)


@case(7, "replay of a dir, a broken link, another tool's MCAP: one clear line each, exit 2")
def replay_of_odd_paths(tmp: Path):
    (tmp / "x.mcap").mkdir()
    (tmp / "link.mcap").symlink_to(tmp / "nowhere.mcap")
    _foreign_mcap(tmp / "other.mcap")
    results = [
        run_module("museum.replay", name, "--save", "out.rrd", cwd=tmp)
        for name in ("x.mcap", "link.mcap", "other.mcap")
    ]
    held = all(p.returncode == 2 and clean(p) and p.stderr.count("\n") == 1 for p in results)
    return held, "; ".join(summary_of(p) for p in results)


# --- 8, 9. intervals and escaping ------------------------------------------------------------------------


@case(8, "report of 2 episodes: no interval drawn ('too few'), nothing outside 0-100 %")
def small_samples_draw_no_impossible_interval(tmp: Path):
    d = tmp / "D"
    run_module(RUN, *run_cmd(str(d), "episodes=2", "steps=500", "mode=apf"), cwd=tmp)
    proc = report(tmp, d)
    md = (tmp / "report" / "report.md").read_text() if (tmp / "report" / "report.md").exists() else ""
    held = proc.returncode == 0 and "too few for an interval" in md and "±" not in md
    return held, f"{summary_of(proc)}; 'too few' shown: {'too few for an interval' in md}"


@case(9, "names from logs with <script> and | are escaped in report.md and report.html")
def report_escapes_text_from_logs(tmp: Path):
    d = job(tmp, "D", "tag='<script>alert(1)</script>|x'", "team.name='<b>bold</b>'")
    run_module(RUN, *run_cmd(str(tmp / "E"), "episodes=3", "steps=500", "team.name='<b>bold</b>'"), cwd=tmp)
    proc = report(tmp, d, tmp / "E")
    md = (tmp / "report" / "report.md").read_text() if proc.returncode == 0 else ""
    page = (tmp / "report" / "report.html").read_text() if proc.returncode == 0 else ""
    raw = [s for s in ("<script>", "<b>") if s in md or s in page]
    return (
        proc.returncode == 0 and not raw and "&lt;b&gt;" in md,
        f"{summary_of(proc)}; raw markup found: {raw}",
    )


# --- 10, 11. bad input, completely ---------------------------------------------------------------------


def numeric_fields():
    """(dotted path, build) for every numeric field of every schema: ``build(value, how)`` makes a config
    with that field set to ``value`` through ``from_dict`` or ``Config(...)``."""
    import dataclasses

    from museum.config import SECTIONS, AdjustMode, Config, LearnMode, from_dict

    def build(section: str | None, name: str, is_list: bool, mode: type):
        def make(value, how):
            v = [value, 1.0] if is_list and name == "speed_factors" else ([value] if is_list else value)
            extra = {"scenario": {"n_robots": 2}} if name == "speed_factors" else {}
            if how == "from_dict":
                mode_raw = {"name": "all" if mode is AdjustMode else "learn"}
                raw = {"mode": mode_raw, **extra}
                if section == "mode":
                    mode_raw[name] = v
                elif section:
                    raw.setdefault(section, {})[name] = v
                else:
                    raw[name] = v
                return from_dict(raw)
            kwargs = {"mode": mode(**({name: v} if section == "mode" else {}))}
            if section and section != "mode":
                schema = SECTIONS[section]
                kwargs[section] = schema(
                    **{name: v, **(extra.get(section, {}) if section == "scenario" else {})}
                )
                if name == "speed_factors":
                    kwargs["scenario"] = SECTIONS["scenario"](n_robots=2)
            elif not section:
                kwargs[name] = v
            return Config(**kwargs)

        return make

    out = []
    groups = [(name, schema, LearnMode) for name, schema in SECTIONS.items()]
    groups += [("mode", AdjustMode, AdjustMode), (None, Config, LearnMode)]
    for section, schema, mode in groups:
        for f in dataclasses.fields(schema):
            if "range" in f.metadata:
                is_list = "list" in str(f.type)
                path = f"{section}.{f.name}" if section else f.name
                out.append((path + ("[0]" if is_list else ""), build(section, f.name, is_list, mode)))
    return out


@case(
    10, "every numeric field x {nan, inf, -inf}, through from_dict and Config(...): refused, naming the field"
)
def every_numeric_field_refuses_non_finite(tmp: Path):
    from museum.config import ConfigError

    failures, tried = [], 0
    for path, build in numeric_fields():
        for bad in (float("nan"), float("inf"), float("-inf")):
            for how in ("from_dict", "Config"):
                tried += 1
                try:
                    build(bad, how)
                    failures.append(f"{path}={bad} via {how} accepted")
                except ConfigError as err:
                    if path.split("[")[0] not in str(err):
                        failures.append(f"{path}: message does not name it: {err}")
    return not failures, f"{tried} tries, {len(failures)} failures {failures[:3]}"


CLI_BAD = ("scenario.robot_speed=nan", "team.lead_speed_factor=nan", "team.speed_factors=[1,nan]",
           "behaviour.wall_range=inf", "targets.heading_noise=inf", "scenario.sense_radius=nan", "learn.q_init=inf",
           "learn.explore=nan", "learn.time_unit=inf", "scenario.arena=nan", "scenario.dt=inf", "scenario.dt=1e10",
           "learn.weights=[nan,1,3]", "learn.max_robots_state=300", "learn.max_robots_state=100000")  # fmt: skip


CLI_BAD_RUN = ("scenario.robot_speed=nan", "team.speed_factors=[1,nan]", "learn.max_robots_state=100000")
"""of CLI_BAD, one of each kind (a scalar, a list, a range) through the command line itself; every value
of CLI_BAD is composed as the command line composes it (``museum.config.compose``: Hydra's parse of the
override, then the same validation), which takes no process of its own"""


@case(10, "15 non-finite or out-of-range values on the command line: exit 2, one line naming the field")
def command_line_refuses_bad_numbers(tmp: Path):
    from museum.config import ConfigError, compose

    bad = []
    for override in CLI_BAD:
        field = override.split("=")[0]
        try:
            compose(["episodes=1", "steps=10", override])
            bad.append(f"{override}: accepted")
        except ConfigError as err:
            if field not in str(err) or "\n" in str(err):
                bad.append(f"{override}: {err}")
    for override in CLI_BAD_RUN:
        proc = run_module(RUN, *run_cmd(str(tmp / "D"), "episodes=1", "steps=10", override), cwd=tmp)
        field = override.split("=")[0]
        if (
            proc.returncode != 2
            or not clean(proc)
            or field not in proc.stderr
            or (tmp / "D" / "episodes").exists()
        ):
            bad.append(f"{override} (command line): {summary_of(proc)}")
    return not bad, f"{len(CLI_BAD) - len(bad)} of {len(CLI_BAD)} refused cleanly {bad[:2]}"


@case(10, "run_job(Config(mode=AdjustMode(ratio=1.5))) and a Config changed after it was built: ConfigError")
def python_configs_are_checked(tmp: Path):
    from museum.config import AdjustMode, Config, ConfigError, LearnMode
    from museum.jobs.job import run_job

    seen = []
    try:
        run_job(Config(mode=AdjustMode(name="all", ratio=1.5)), None)
    except ConfigError as err:
        seen.append(str(err))
    cfg = Config(mode=LearnMode(), episodes=1, steps=10)
    cfg.scenario.dt = float("nan")
    try:
        run_job(cfg, None)
    except ConfigError as err:
        seen.append(str(err))
    held = len(seen) == 2 and "mode.ratio" in seen[0] and "scenario.dt" in seen[1]
    return held, f"refused: {seen}"


@case(10, "the bench with a bad argument: exit 2, one line")
def bench_refuses_bad_arguments(tmp: Path):
    proc = run_module("museum.bench", "--steps", "0", "--no-logging", cwd=tmp)
    return proc.returncode == 2 and clean(proc) and "steps" in proc.stderr, summary_of(proc)


@case(
    11,
    "steps=1e10 with logs, and a million robots under first-arrival credit: refused in seconds with the memory estimate",
)
def work_that_cannot_fit_is_refused(tmp: Path):
    out = []
    for overrides in (
        ("steps=10000000000",),
        # sensing is O(n), so robots alone fit; first-arrival credit (M3) keeps an n_r x n_t onset table
        (
            "scenario.n_robots=1000000",
            "scenario.n_targets=250000",
            "scenario.arena=10000",
            "steps=1",
            "learn.tracking_credit=first",
        ),  # fmt: skip
    ):
        t0 = time.monotonic()
        proc = run_module(RUN, *run_cmd(str(tmp / "D"), "episodes=1", *overrides), cwd=tmp, timeout=60)
        took = time.monotonic() - t0
        out.append(
            (
                proc.returncode == 2 and clean(proc) and "GiB" in proc.stderr and took < 20,
                f"{took:.1f} s {summary_of(proc)}",
            )
        )
    return all(h for h, _ in out), "; ".join(o for _, o in out)


@case(11, "(max_targets_state+1)*(max_robots_state+1) > 256 states: refused (states are one byte in the log)")
def state_index_wider_than_a_byte_is_refused(tmp: Path):
    proc = run_module(
        RUN, *run_cmd(str(tmp / "D"), "episodes=1", "steps=10", "learn.max_robots_state=100"), cwd=tmp
    )
    return proc.returncode == 2 and "256" in proc.stderr and clean(proc), summary_of(proc)


# --- 12. environment errors ----------------------------------------------------------------------------


@case(
    12,
    "disk full (a 300 KiB tmpfs): a run that would not fit refused up front naming the estimate and the "
    "free space; a report that fills it: exit 1, one line naming the file and 'No space left'; files intact",
)
def disk_full_is_one_line(tmp: Path):
    disk = tmp / "disk"
    logs = job(tmp, "logs")
    with mounted(disk, "-t", "tmpfs", "-o", "size=300k", "tmpfs") as ok:
        if not ok:
            return None, "skipped: cannot mount a tmpfs here (needs root)"
        (disk / "keep.txt").write_text("mine")
        proc = run_module(RUN, *run_cmd(str(disk / "run"), "episodes=4", "steps=20000", "workers=2"), cwd=tmp)
        refused = proc.returncode == 1 and clean(proc) and "would take up to about" in proc.stderr
        refused = refused and "free on the disk" in proc.stderr and not (disk / "run" / "episodes").exists()
        (disk / "filler").write_bytes(b"x" * 200_000)  # what the report writes then cannot fit
        report_run = report(tmp, logs, out=str(disk / "report"))
        kept = (disk / "keep.txt").read_text() == "mine"
        temps = list(disk.rglob(".*tmp*"))
        named = "No space left" in report_run.stderr and str(disk / "report") in report_run.stderr
        held = refused and report_run.returncode == 1 and clean(report_run) and named and kept and not temps
        return held, (f"run: {summary_of(proc)}; report: {summary_of(report_run)}; keep.txt intact: {kept}; "
                      f"temp files: {len(temps)}")  # fmt: skip


@case(12, "read-only run dir, report --out and replay --save: exit 1, one line each, nothing changed")
def read_only_folders_are_one_line(tmp: Path):
    d = job(tmp, "ro/run")
    log = d / "episodes" / "ep_000.mcap"
    before = snapshot(tmp / "ro")
    with read_only(tmp / "ro") as ok:
        if not ok:
            return None, "skipped: cannot bind-mount read-only here (needs root)"
        runs = [
            run_module(RUN, *run_cmd(str(d), "episodes=5", "steps=500"), cwd=tmp),
            run_module(RUN, *run_cmd(str(tmp / "ro" / "new"), "episodes=1", "steps=50"), cwd=tmp),
            run_module("museum.analysis.report", str(d), "--out", str(tmp / "ro" / "report"), cwd=tmp),
            run_module("museum.replay", str(log), "--save", str(tmp / "ro" / "ep.rrd"), cwd=tmp),
        ]
    same = snapshot(tmp / "ro") == before
    held = all(p.returncode == 1 and clean(p) and "Read-only" in p.stderr for p in runs) and same
    return held, "; ".join(summary_of(p) for p in runs) + f"; unchanged: {same}"


@case(
    12, "a file where a folder belongs (run dir, report --out, paper --out, replay --save dir): one line each"
)
def a_file_where_a_folder_belongs(tmp: Path):
    f = tmp / "afile"
    f.write_text("mine")
    d = job(tmp, "D")
    runs = [
        run_module(RUN, *run_cmd(str(f), "episodes=1", "steps=50"), cwd=tmp),
        run_module("museum.analysis.report", str(d), "--out", str(f), cwd=tmp),
        run_module("museum.pipelines.paper", "--out", str(f), *TINY, cwd=tmp),
        run_module(
            "museum.replay", str(d / "episodes" / "ep_000.mcap"), "--save", str(f / "ep.rrd"), cwd=tmp
        ),
    ]
    held = (
        all(p.returncode in (1, 2) and clean(p) and p.stderr.strip() for p in runs)
        and f.read_text() == "mine"
    )
    return held, "; ".join(summary_of(p) for p in runs)


@case(12, "pipelines.paper mode=bogus / episodes=abc: refused in seconds, before any job runs")
def paper_refuses_bad_overrides_first(tmp: Path):
    out = []
    for override in ("mode=bogus", "episodes=abc", "scenario.dt=nan"):
        t0 = time.monotonic()
        proc = run_module("museum.pipelines.paper", "--out", "P", override, cwd=tmp)
        ran = (tmp / "P" / "simplest").exists()
        out.append((proc.returncode == 2 and clean(proc) and override.split("=")[0] in proc.stderr and not ran,
                    f"{override}: {summary_of(proc)} in {time.monotonic() - t0:.1f} s"))  # fmt: skip
    return all(h for h, _ in out), "; ".join(o for _, o in out)


@case(12, "a sweep with scenario.dt=nan: that job fails naming scenario.dt, the other completes")
def sweep_error_names_the_field(tmp: Path):
    proc = run_module(
        RUN,
        "-m",
        "scenario.dt=nan,0.1",
        "episodes=1",
        "steps=50",
        f"hydra.sweep.dir={tmp / 'S'}",
        "progress=false",
        cwd=tmp,
    )
    status = json.loads((tmp / "S" / "sweep.json").read_text())
    states = sorted(s["status"] for s in status.values())
    named = any("scenario.dt" in (s["error"] or "") for s in status.values())
    return proc.returncode == 1 and states == [
        "complete",
        "failed",
    ] and named, f"exit {proc.returncode}; {states}; names scenario.dt: {named}"


# --- the command ---------------------------------------------------------------------------------------


def run_case(c: Case, scratch: Path | None = None) -> tuple[bool | None, str]:
    """Run one case in a fresh scratch dir; an exception in the case itself is a failure, shown."""
    with tempfile.TemporaryDirectory(prefix=f"museum-fault-{c.name}-") as tmp:
        try:
            return c.run(Path(scratch or tmp))
        except Exception as err:  # the case's own machinery broke: say what, do not hide it
            return False, f"case raised {type(err).__name__}: {err}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only cases whose name contains this")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    args = ap.parse_args(argv)
    chosen = [c for c in CASES if args.k in c.name]
    if args.list:
        for c in chosen:
            print(f"{c.item:>2} {c.name}: {c.expected}")
        return 0
    failed = 0
    for c in chosen:
        t0 = time.monotonic()
        held, observed = run_case(c)
        verdict = "skip" if held is None else ("ok" if held else "FAIL")
        failed += held is False
        print(f"[{verdict:>4}] {c.item:>2} {c.name} ({time.monotonic() - t0:.1f} s)\n"
              f"       expected: {c.expected}\n       observed: {observed}", flush=True)  # fmt: skip
    print(f"{len(chosen) - failed} held, {failed} failed")
    return 1 if failed else 0


def cli() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    cli()
