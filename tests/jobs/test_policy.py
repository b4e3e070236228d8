"""Outside policies as a mode (mode=policy, museum.jobs.policy): the same world, logs, rows and report as every
built-in mode, and one clear paragraph for every way a policy can go wrong."""

import importlib
import math
import os
from pathlib import Path

import numpy as np
import pytest

from museum.config import Config, ConfigError, PolicyConfig, PolicyMode, identity
from museum.jobs.job import simulate
from museum.jobs.policy import PolicyError, run_policy_episode
from museum.model.kernel_data import DECISION_COLUMN, N_DECISION_FIELDS
from tests.conftest import run_module

ROOT = Path(__file__).resolve().parents[2]
SEEN: list = []
"""what ``recording`` saw and did, in this process"""


def recording(env):
    """The random policy, remembering each (step, actions) it returned."""
    from museum.policies import random

    inner = random(env)

    def policy(observations):
        actions = inner(observations)
        SEEN.append((env.t, {a: np.array(v) for a, v in actions.items()}))
        return actions

    return policy


def failing_at_episode_2(env):
    """The constant policy, which raises in episode 2."""
    from museum.policies import constant

    inner = constant(env)

    def policy(observations):
        if env.episode == 2:
            raise RuntimeError("the network is not loaded")
        return inner(observations)

    return policy


def policy_cfg(factory="museum.policies:constant", **policy) -> Config:
    """``small_cfg`` of an outside policy: 600 steps of the simplest scenario, in this process."""
    return Config(mode=PolicyMode(), policy=PolicyConfig(factory=factory, **policy), steps=600, episodes=2,
                  workers=1, progress=False)  # fmt: skip


def test_a_policy_of_weight_1_is_the_potential_field_bit_for_bit(small_cfg):
    """The constant example takes the weight 1 of learn.weights: the pure potential field, chosen from
    outside. Its episodes are apf's, step for step: the same scene, the same target motions and wander."""
    apf = small_cfg("apf", steps=600)
    policy = policy_cfg()
    for k in (0, 1):
        a, b = simulate(apf, k, record=True), simulate(policy, k, record=True)
        for name in ("robot_xy", "target_xy", "observed", "weight", "state"):
            np.testing.assert_array_equal(getattr(a.trace, name), getattr(b.trace, name), err_msg=name)
        assert a.metrics == b.metrics


def test_a_policys_targets_move_as_in_every_other_mode(small_cfg):
    """Common random numbers: random-walk targets draw from their own stream, so episode k's targets move
    the same under a random velocity policy as under the learner."""
    learn = small_cfg("learn", steps=600)
    policy = policy_cfg("museum.policies:random", action_type="velocity")
    a, b = simulate(learn, 3, record=True), simulate(policy, 3, record=True)
    np.testing.assert_array_equal(a.trace.target_xy, b.trace.target_xy)
    assert not np.array_equal(a.trace.robot_xy, b.trace.robot_xy)


@pytest.mark.parametrize("action_type", ["discrete", "velocity"])
def test_every_action_and_its_reward_terms_round_trip_through_the_log(small_cfg, tmp_path, action_type):
    from museum.jobs.job import run_job
    from museum.jobs.policy import policy_env
    from museum.logs.reader import read_episode

    cfg = policy_cfg("tests.jobs.test_policy:recording", action_type=action_type, decision_steps=7)
    seen = importlib.import_module("tests.jobs.test_policy").SEEN  # the module the factory path names
    seen.clear()
    run_job(cfg, tmp_path / "job")
    first = seen[: len(seen) // 2]  # episode 0's, then episode 1's
    log = read_episode(tmp_path / "job" / "episodes" / "ep_000.mcap")
    dec, rew = log.decisions, log.rewards
    assert len(dec) == 2 * math.ceil(600 / 7) == 2 * len(first)
    assert dec["step"].tolist() == [t for t, _ in first for _ in (0, 1)]
    assert dec["robot"].tolist() == [0, 1] * len(first)
    chosen = [actions[f"robot_{i}"] for _, actions in first for i in (0, 1)]
    if action_type == "velocity":
        np.testing.assert_array_equal(np.stack(dec["velocity"]), np.stack(chosen))
    else:
        assert "velocity" not in dec
        assert dec["action"].tolist() == [int(a) for a in chosen]
        assert dec["weight"].tolist() == [cfg.learn.weights[int(a)] for a in chosen]
    # the reward of each interval, term by term, is what the env gave for it (the env's terms are pinned
    # on a hand-built scene in tests/test_env.py)
    env = policy_env(cfg)
    env.reset(seed=cfg.seed, options={"episode": 0})
    expected = []
    for t, actions in first:
        env.step(actions)
        expected += [(t + min(7, 600 - t), i, *env.reward_terms[i]) for i in (0, 1)]
    got = list(zip(rew["step"], rew["robot"], rew["tt"], rew["nr"], rew["sc"], rew["wt"], strict=True))
    assert got == expected[: len(got)] and len(got) == len(expected) - 2  # the last interval has no decision
    np.testing.assert_array_equal(rew["total"], rew["tt"] + rew["nr"] + rew["wt"] + rew["sc"])
    assert (rew["state"].to_numpy() == dec["state"].to_numpy()[:-2]).all()


def test_the_random_example_is_the_same_for_a_seed_and_another_for_another_episode(small_cfg):
    cfg = policy_cfg("museum.policies:random")
    a, b, c = (run_policy_episode(cfg, k, record=True).trace.decisions for k in (0, 0, 1))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, DECISION_COLUMN["action"]], c[:, DECISION_COLUMN["action"]])
    assert a.shape[1] == N_DECISION_FIELDS


BAD = {
    "raises": ("lambda obs: 1 / 0", "the policy raised ZeroDivisionError"),
    "not a dict": ("lambda obs: [1, 1]", "not a dict of actions by agent"),
    "missing agent": ("lambda obs: {'robot_0': 1}", "no action for robot_1"),
    "unknown agent": ("lambda obs: {'robot_0': 1, 'robot_1': 1, 'robot_7': 1}", "'robot_7', not an agent"),
    "out of space": (
        "lambda obs: {'robot_0': 1, 'robot_1': 3}",
        "the action of robot_1 is 3, which is outside",
    ),
    "negative": ("lambda obs: {'robot_0': -1, 'robot_1': 1}", "the action of robot_0 is -1"),
    "float index": ("lambda obs: {'robot_0': 1.0, 'robot_1': 1}", "the action of robot_0 is 1.0"),
    "nan velocity": (
        "lambda obs: {'robot_0': [np.nan, 0.0], 'robot_1': [0.0, 0.0]}",
        "robot_0 is [nan, 0.0]",
    ),
    "inf velocity": (
        "lambda obs: {'robot_0': [0.0, 0.0], 'robot_1': [np.inf, 0.0]}",
        "robot_1 is [inf, 0.0]",
    ),
    "too fast": ("lambda obs: {'robot_0': [1.5, 0.0], 'robot_1': [0.0, 0.0]}", "robot_0 is [1.5, 0.0]"),
    "one number": ("lambda obs: {'robot_0': 0.5, 'robot_1': [0.0, 0.0]}", "robot_0 is 0.5"),
}


def bad_policy(env):
    """The policy ``BAD[os.environ['MUSEUM_TEST_BAD']]`` names."""
    return eval(BAD[os.environ["MUSEUM_TEST_BAD"]][0])


@pytest.mark.parametrize("case", BAD)
def test_a_policy_that_fails_is_one_message_naming_the_step_the_agent_and_the_value(
    small_cfg, monkeypatch, case
):
    monkeypatch.setenv("MUSEUM_TEST_BAD", case)
    velocity = "velocity" in case or case in ("too fast", "one number")
    cfg = policy_cfg("tests.jobs.test_policy:bad_policy", action_type="velocity" if velocity else "discrete")
    with pytest.raises(PolicyError) as caught:
        run_policy_episode(cfg, 4)
    text = str(caught.value)
    assert BAD[case][1] in text, text
    assert "episode 4, step 0" in text and "\n" not in text


def test_a_factory_that_does_not_import_or_is_no_callable_is_a_config_error(small_cfg):
    from museum.jobs.policy import check_policy

    for path, words in (
        ("no_such_pkg.mod:make", "does not import"),
        ("museum.policies:nothing", "no callable"),
    ):
        with pytest.raises(ConfigError, match=words):
            check_policy(policy_cfg(path))
    for path in ("museum.policies", "museum policies:x", ":x", "a:"):
        with pytest.raises(ConfigError, match="PKG.MODULE:FACTORY"):
            policy_cfg(path)


def test_a_checkpoint_is_known_by_its_bytes_not_its_place(small_cfg, tmp_path):
    one, same, other = tmp_path / "one.zip", tmp_path / "copy.zip", tmp_path / "other.zip"
    one.write_bytes(b"weights 1")
    same.write_bytes(b"weights 1")
    other.write_bytes(b"weights 2")
    ids = [identity(policy_cfg(checkpoint=str(p))) for p in (one, same, other)]
    assert ids[0] == ids[1] != ids[2]
    assert "policy.checkpoint" not in ids[0] and len(ids[0]["policy.checkpoint_sha256"]) == 64
    with pytest.raises(ConfigError, match="is not a file"):
        policy_cfg(checkpoint=str(tmp_path / "missing.zip"))


def test_arm_labels_of_outside_policies():
    from museum.analysis.arms import arm, arm_mode

    row = {
        "mode": "policy",
        "policy_factory": "pkg.agents:ppo",
        "policy_checkpoint_sha256": "0123456789abcdef",
    }
    assert arm({**row, "policy_action_type": "discrete"}) == "policy:ppo@01234567"
    assert arm({**row, "policy_action_type": "velocity"}) == "policy:ppo@01234567 (velocity)"
    assert (
        arm(
            {"mode": "policy", "policy_factory": "museum.policies:constant", "policy_action_type": "discrete"}
        )
        == "policy:constant"
    )
    assert arm_mode("policy:ppo@01234567 (velocity)") == "policy" and arm_mode("selective 0.5") == "selective"


def test_a_failing_policy_stops_with_one_paragraph_and_keeps_the_episodes_before(tmp_path):
    out = tmp_path / "run"
    done = run_module("museum.run", "mode=policy", "policy.factory=tests.jobs.test_policy:failing_at_episode_2",
                      "episodes=4", "steps=300", "workers=1", "progress=false", f"hydra.run.dir={out}",
                      cwd=tmp_path, env={"PYTHONPATH": str(ROOT)})  # fmt: skip
    assert done.returncode == 1, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert "episode 2, step 0: the policy raised RuntimeError: the network is not loaded" in lines[0]
    assert sorted(p.name for p in (out / "episodes").glob("*.mcap")) == ["ep_000.mcap", "ep_001.mcap"]
    missing = run_module("museum.run", "mode=policy", "policy.factory=nowhere.agents:ppo", "steps=300",
                         f"hydra.run.dir={tmp_path / 'other'}", cwd=tmp_path)  # fmt: skip
    assert missing.returncode == 2 and "module 'nowhere.agents' does not import" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1, missing.stderr


def test_a_policy_sweeps_with_the_built_in_modes_and_stands_beside_them_in_the_report(tmp_path):
    """``-m mode=apf,learn,policy``: the policy's arm is in the report's per-arm table and Fig. 3, and the
    paper's claims are decided on the paper's arms alone (the same verdicts without the policy's rows)."""
    sweep = tmp_path / "sweep"
    done = run_module("museum.run", "-m", "mode=apf,learn,policy", "policy.factory=museum.policies:constant",
                      "episodes=3", "steps=1000",
                      "progress=false", f"hydra.sweep.dir={sweep}", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = run_module("museum.analysis.report", sweep, "--out", tmp_path / "report", cwd=tmp_path)
    assert report.returncode == 0, report.stderr
    text = (tmp_path / "report" / "report.md").read_text()
    outside = text.split("## Outside policies against the paper's arms", 1)[1].split("\n## ", 1)[0]
    beside_apf = [line for line in outside.splitlines() if "| policy:constant | apf " in line]
    # apf's own episodes, exactly: no difference in any measure
    assert len(beside_apf) == 1 and beside_apf[0].count("0.0 (n=3, too few for an interval), p = nan") == 2
    assert "| 0.00 (n=3, too few for an interval), p = nan" in beside_apf[0]
    per_arm = text.split("## Per arm", 1)[1].split("\n## ", 1)[0]
    assert [line.split("|")[4].strip() for line in per_arm.splitlines() if line.startswith("| simplest")] == [
        "apf", "learn", "policy:constant"]  # fmt: skip
    from museum.analysis.arms import arms
    from museum.analysis.claims import evaluate_claims
    from museum.analysis.load import load_rows

    df, _ = load_rows([sweep], workers=1)
    df["arm"] = arms(df)
    with_policy = evaluate_claims(df)
    without = evaluate_claims(df[df["arm"] != "policy:constant"])
    assert [(c.paper, r) for c, r in with_policy] == [(c.paper, r) for c, r in without]


def test_the_readmes_example_policy_runs_as_written(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    code = readme.split("**Outside policies are a mode**", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "readme_policies.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    result = run_policy_episode(policy_cfg("readme_policies:largest_weight"), 0, record=True)
    assert set(result.trace.weight.ravel().tolist()) == {3.0}  # the largest of learn.weights, every step


def test_the_report_pairs_each_outside_policy_with_each_paper_arm_on_the_same_episodes():
    import pandas as pd

    from museum.analysis.report import outside_policy_table

    def rows(arm, mode, waste, track, busy):
        return [{"scenario": "simplest", "team": "homogeneous", "n_robots": 2, "arm": arm, "mode": mode,
                 "seed": 0, "steps": 100, "episode": k, "waste_pct": w, "track_pct": t, "busy_robots": b}
                for k, (w, t, b) in enumerate(zip(waste, track, busy, strict=True))]  # fmt: skip

    df = pd.DataFrame(rows("apf", "apf", [90, 80, 70], [99, 98, 97], [2, 2, 2])
                      + rows("policy:p", "policy", [10, 20, 40], [89, 88, 88], [1, 1.5, 1])
                      + rows("learn", "learn", [30, 20], [99, 99], [1.5, 1.5]))  # fmt: skip
    table = outside_policy_table(df)
    assert table[["policy", "minus", "pairs"]].values.tolist() == [
        ["policy:p", "apf", 3],
        ["policy:p", "learn", 2],
    ]
    apf = table.iloc[0]
    assert apf["waste (points)"].startswith("-56.7 ")  # (-80 - 60 - 30) / 3, paired by episode
    assert apf["track (points)"].startswith("-9.7 ") and apf["busy robots"].startswith("-0.83 ")
    assert table.iloc[1]["waste (points)"].startswith("-10.0 (n=2")  # only the episodes both ran


def test_the_policy_section_is_no_part_of_another_modes_identity():
    """A sweep over modes sets the policy for all its jobs; the others' episodes do not depend on it, so an
    apf job of such a sweep is the same configuration as a plain apf job (its logs resume, pool, compare)."""
    from museum.config import ApfMode, LearnMode

    for mode in (ApfMode(), LearnMode()):
        plain, swept = Config(mode=mode), Config(mode=mode, policy=PolicyConfig(factory="mypkg.agents:ppo"))
        assert identity(plain) == identity(swept)
        assert not [k for k in identity(plain) if k.startswith("policy")]
    assert identity(policy_cfg("a.b:c"))["policy.factory"] == "a.b:c"
