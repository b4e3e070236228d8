"""The deep-MARL baseline (pipelines.marl, the marl extra): a tiny training of each preset, its checkpoints,
resume and refusal, and its evaluation through mode=policy into logs the report reads."""

import importlib.util
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import run_module

# found, not imported: importing torch takes 2 s, paid by every pytest process that collects this file
pytestmark = pytest.mark.skipif(
    any(importlib.util.find_spec(name) is None for name in ("stable_baselines3", "supersuit")),
    reason="the marl extra: pip install -e '.[marl]' (CI installs it)",
)

ROLLOUT = 2 * 1024
"""agent-steps of one PPO rollout here: n_steps (PPO_SETTINGS) for each of the two robots; a training runs
whole rollouts, to the first multiple at or above --agent-steps"""
TINY = ("--agent-steps", str(ROLLOUT), "--checkpoint-every", str(ROLLOUT // 2), "--no-progress", "steps=400")


@pytest.mark.parametrize("preset", ["velocity", "discrete"])
def test_a_tiny_training_checkpoints_and_its_policy_runs_through_the_pipeline(tmp_path, preset):
    from museum.logs.reader import read_episode

    out = tmp_path / "ppo"
    done = run_module("museum.pipelines.marl", "--out", out, "--preset", preset, "--episodes", "2", *TINY,
                      cwd=tmp_path, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (out / "checkpoints").glob("*.zip")) == [
        f"step_{ROLLOUT // 2:012d}.zip", f"step_{ROLLOUT:012d}.zip"]  # fmt: skip
    curve = (out / "curve.csv").read_text().splitlines()
    assert curve[0] == "agent_steps,waste_pct,track_pct,busy_robots"
    decision_steps = 10 if preset == "velocity" else 50
    per_episode = 2 * -(-400 // decision_steps)  # two robots, one agent-step each per decision
    assert [int(line.split(",")[0]) for line in curve[1:]] == list(
        range(per_episode, ROLLOUT + 1, per_episode)
    )
    from museum.config import checkpoint_sha256

    digest = checkpoint_sha256(str(out / "policy.zip"))
    job_dir = out / "eval" / digest[:8]
    summary = json.loads((job_dir / "job.json").read_text())
    assert summary["status"] == "complete", summary
    log = read_episode(job_dir / "episodes" / "ep_001.mcap")
    row = log.summary["row"]
    assert row["policy_factory"] == "museum.pipelines.marl:ppo_policy" and row["policy_action_type"] == preset
    assert row["policy_checkpoint_sha256"] == digest
    assert len(log.decisions) == per_episode
    assert ("velocity" in log.decisions) == (preset == "velocity")


def test_a_stopped_training_resumes_from_its_last_checkpoint_and_another_one_is_refused(tmp_path):
    out = tmp_path / "ppo"
    args = [sys.executable, "-m", "museum.pipelines.marl", "--out", str(out), "--episodes", "0",
            "--agent-steps", "40000", "--checkpoint-every", "800", "--no-progress", "steps=400"]  # fmt: skip
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "checkpoints").glob("*.zip")) and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "stopped; the last checkpoint is kept" in err and "Traceback" not in err, err
    kept = sorted((out / "checkpoints").glob("*.zip"))[-1]
    steps = int(kept.stem.split("_")[1])
    longer = [*args[2:8], str(steps + 800), *args[9:]]  # the same training, to 800 agent-steps more
    again = run_module(*longer, cwd=tmp_path, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"resuming from {kept} ({steps} agent-steps)" in again.stderr
    assert f"for {steps + ROLLOUT} agent-steps" in again.stdout  # one more whole rollout
    other = run_module("museum.pipelines.marl", "--out", out, "--preset", "discrete", *TINY, cwd=tmp_path)
    assert other.returncode == 2
    assert (
        "holds a training of another configuration (differing in action_type, decision_steps, preset)"
        in other.stderr
    )


def test_bad_options_and_a_missing_extra_are_one_line(tmp_path):
    bad = run_module("museum.pipelines.marl", "--out", tmp_path / "x", "--agent-steps", "0", cwd=tmp_path)
    assert bad.returncode == 2 and "--agent-steps=0 is not allowed" in bad.stderr
    hidden = "import sys; sys.modules['stable_baselines3'] = None; from museum.pipelines.marl import main; sys.exit(main(['--out', 'x']))"
    done = subprocess.run([sys.executable, "-c", hidden], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 2 and 'pip install -e ".[marl]"' in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not Path(tmp_path / "x").exists()


def test_a_bad_override_and_an_unwritable_folder_are_one_line(tmp_path):
    bad = run_module("museum.pipelines.marl", "--out", tmp_path / "x", "scenario.n_robots=0", cwd=tmp_path)
    assert bad.returncode == 2 and "scenario.n_robots=0" in bad.stderr and "Traceback" not in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    from tests.faults import read_only

    locked = tmp_path / "locked"
    locked.mkdir()
    with read_only(locked) as mounted:
        if not mounted:
            pytest.skip("cannot bind-mount read-only here (needs root)")
        done = run_module("museum.pipelines.marl", "--out", locked / "ppo", *TINY, cwd=tmp_path)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "read-only" in done.stderr.lower(), done.stderr
