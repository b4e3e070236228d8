"""museum.env: PettingZoo's own API and seed tests, and the env against museum.run's episodes."""

import re

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

from museum.config import AdjustMode, ApfMode, Config, LearnMode, ScenarioConfig  # noqa: E402
from museum.env import parallel_env  # noqa: E402
from museum.model.episode import run_episode  # noqa: E402

SMALL = dict(steps=300, episodes=1)
EXTENDED = ScenarioConfig(name="extended", arena=6.0, n_robots=6, n_targets=3)


@pytest.mark.parametrize("action_type", ["discrete", "velocity"])
@pytest.mark.parametrize("observation_type", ["paper", "local"])
# a robot that senses nothing has an all-zero local observation: api_test's hint, not a defect
@pytest.mark.filterwarnings("ignore:Observation numpy array is all zeros")
def test_pettingzoo_parallel_api_and_seed_tests(action_type, observation_type):
    def make():
        return parallel_env(
            Config(mode=LearnMode(), scenario=EXTENDED, **SMALL), action_type=action_type,
            observation_type=observation_type, decision_steps=3,
        )  # fmt: skip

    parallel_api_test(make(), num_cycles=200)
    parallel_seed_test(make, num_cycles=200)
    api_test(parallel_to_aec(make()), num_cycles=50)  # the AEC API, through PettingZoo's own conversion
    env = make()
    observations, _ = env.reset(seed=1)
    for agent, obs in observations.items():  # exactly of the space's dtype, not a Python int
        space = env.observation_space(agent)
        assert np.asarray(obs).dtype == space.dtype and space.contains(obs), (agent, type(obs))


@pytest.mark.parametrize("decision_steps", [1, 7])
def test_fixed_weights_reproduce_museum_run_exactly(decision_steps):
    """Weight 1 for every robot is the apf mode: the env's trajectory is museum.run's, bit for bit."""
    cfg = Config(mode=ApfMode(), scenario=EXTENDED, steps=700)
    want = run_episode(cfg, 3, record=True).trace
    env = parallel_env(cfg, decision_steps=decision_steps)
    one = list(env.weights).index(1.0)
    env.reset(seed=cfg.seed, options={"episode": 3})
    t = 0
    while env.agents:
        env.step({a: one for a in env.agents})
        t = min(t + decision_steps, cfg.steps)
        if t < cfg.steps:
            np.testing.assert_array_equal(env.world.robot_xy.astype(np.float32), want.robot_xy[t])
            np.testing.assert_array_equal(env.world.target_xy.astype(np.float32), want.target_xy[t])
    assert t == cfg.steps


def test_replaying_a_learning_run_weights_reproduces_it():
    """The weights a learning run chose, step by step, as discrete actions: the same episode."""
    cfg = Config(mode=LearnMode(), steps=2000)
    run = run_episode(cfg, 1, record=True)
    env = parallel_env(cfg)
    env.reset(seed=cfg.seed, options={"episode": 1})
    index = {float(np.float32(w)): a for a, w in enumerate(env.weights)}
    for t in range(cfg.steps - 1):
        obs, *_ = env.step({a: index[float(run.trace.weight[t, i])] for i, a in enumerate(env.agents)})
        np.testing.assert_array_equal(env.world.robot_xy.astype(np.float32), run.trace.robot_xy[t + 1])
        assert [obs[a] for a in env.agents] == run.trace.state[
            t + 1
        ].tolist()  # 'paper' = the learner's state
    _, _, _, trunc, infos = env.step(dict.fromkeys(env.agents, 0))
    assert all(trunc.values()) and not env.agents
    assert infos["robot_0"]["waste_pct"] == pytest.approx(run.metrics["waste_pct"])
    assert infos["robot_0"]["track_pct"] == pytest.approx(run.metrics["track_pct"])


def test_rewards_are_the_paper_terms_on_a_hand_built_scene():
    """Two robots 0.5 m apart, a target between them: each tracks it (TT), senses the other (NR) and is in
    conflict (WT) on every held step; no change of state, so no SC."""
    cfg = Config(mode=LearnMode(), steps=50)
    env = parallel_env(cfg, decision_steps=5)
    env.reset(seed=0)
    env.world.robot_xy[:] = [[1.75, 2.0], [2.25, 2.0]]
    env.world.target_xy[:] = [[2.0, 2.0]]
    env.world.speed[:] = 0.0  # hold the scene still
    env.p = env.p._replace(target_speed=0.0, target_heading_noise=0.0)
    from museum.model import kernel

    kernel.observe(env.world, env.sensing, env._state, env.p)
    _, rewards, *_ = env.step({"robot_0": 0, "robot_1": 2})
    per_step = env.p.reward_track_step + env.p.reward_near_robot_step + env.p.reward_waste_step
    assert rewards == {"robot_0": pytest.approx(5 * per_step), "robot_1": pytest.approx(5 * per_step)}
    assert env.memory.weight.tolist() == [env.weights[0], env.weights[2]]
    # as if robot 0 had seen nothing before: SC = +1 target * reward_sc_target - 1 robot * reward_sc_robot
    env._state[0] = 0
    _, rewards, *_ = env.step({"robot_0": 0, "robot_1": 2})
    assert rewards["robot_0"] == pytest.approx(5 * per_step + env.p.reward_sc_target - env.p.reward_sc_robot)
    assert rewards["robot_1"] == pytest.approx(5 * per_step)


def test_velocity_actions_move_at_most_the_top_speed():
    cfg = Config(mode=ApfMode(), steps=100)
    env = parallel_env(cfg, action_type="velocity")
    env.reset(seed=0)
    start = env.world.robot_xy.copy()
    env.step({"robot_0": np.array([1.0, 0.0], np.float32), "robot_1": np.array([3.0, 4.0], np.float32)})
    moved = env.world.robot_xy - start
    dt, v = cfg.scenario.dt, cfg.scenario.robot_speed
    np.testing.assert_allclose(moved[0], [v * dt, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.hypot(*moved[1]), v * dt, atol=1e-12)  # clipped to [-1, 1], then norm 1


def test_local_observation_by_hand():
    cfg = Config(mode=ApfMode(), scenario=ScenarioConfig(n_robots=3), steps=10)
    env = parallel_env(cfg, observation_type="local")
    env.reset(seed=0)
    env.world.robot_xy[:] = [[1.0, 1.0], [1.5, 1.0], [3.5, 3.5]]
    env.world.target_xy[:] = [[1.0, 1.6]]
    from museum.model import kernel

    kernel.observe(env.world, env.sensing, env._state, env.p)
    kernel.local_observation(env.world, env.sensing, env.p, env._local)
    obs = env._observations()
    # robot 0: target +0.6 north; robot 1 at +0.5 east (sensed), robot 2 far (zeros); own velocity 0
    np.testing.assert_allclose(obs["robot_0"], [0.0, 0.6, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0], atol=1e-6)
    assert env.observation_space("robot_0").contains(obs["robot_0"])


def test_rgb_array_draws_bodies_where_they_are():
    cfg = Config(mode=ApfMode(), steps=10)
    env = parallel_env(cfg, render_mode="rgb_array")
    env.reset(seed=0)
    env.world.robot_xy[:] = [[1.0, 1.0], [3.0, 3.0]]
    env.world.target_xy[:] = [[2.0, 3.5]]
    img = env.render()
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    px = lambda x, y: img[int(256 - y * 64), int(x * 64)].tolist()  # noqa: E731 -- 64 px per m, y up
    assert px(1.0, 1.0) == [60, 110, 220] and px(2.0, 3.5) == [220, 60, 50]
    assert px(1.5, 1.0) == [235, 235, 235] and px(0.05, 3.9) == [255, 255, 255]


def test_bad_arguments_name_the_value():
    cfg = Config(mode=ApfMode(), steps=10)
    for kw, word in (({"action_type": "torque"}, "action_type"), ({"decision_steps": 0}, "decision_steps"),
                     ({"observation_type": "pixels"}, "observation_type")):  # fmt: skip
        with pytest.raises(ValueError, match=word):
            parallel_env(cfg, **kw)


@pytest.mark.parametrize(
    "action_type, bad", [("discrete", 3), ("discrete", -1), ("discrete", 1.5), ("discrete", None),
                         ("velocity", [np.nan, 0.0]), ("velocity", [1.0]), ("velocity", "fast")],
)  # fmt: skip
def test_a_bad_action_is_named_and_changes_nothing(action_type, bad):
    env = parallel_env(Config(mode=ApfMode(), steps=10), action_type=action_type)
    env.reset(seed=0)
    before = env.world.robot_xy.copy()
    actions = {"robot_0": 0 if action_type == "discrete" else np.ones(2), "robot_1": bad}  # the bad one last
    if bad is None:  # an agent left out keeps its previous action: allowed
        env.step(actions)
        return
    weight = env.memory.weight.copy()
    with pytest.raises(ValueError, match="robot_1"):
        env.step(actions)
    np.testing.assert_array_equal(env.world.robot_xy, before)
    np.testing.assert_array_equal(env.memory.weight, weight)  # robot_0's valid action was not applied either
    assert env.t == 0 and not env.world.velocity.any()


@pytest.mark.parametrize("kw", [{"seed": -1}, {"seed": 1.5}, {"seed": "0"}, {"options": {"episode": -2}},
                                {"options": {"episode": True}}])  # fmt: skip
def test_a_bad_reset_is_named(kw):
    env = parallel_env(Config(mode=ApfMode(), steps=10))
    with pytest.raises(ValueError, match="seed|episode"):
        env.reset(**kw)


def test_a_step_after_the_end_says_to_reset():
    env = parallel_env(Config(mode=ApfMode(), steps=4), decision_steps=4)
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 1))
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": 1})
    env.reset()  # the next episode
    assert env._episode == 1 and len(env.agents) == 2


def test_an_action_for_an_unknown_agent_is_named():
    env = parallel_env(Config(mode=ApfMode(), steps=10))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="robot_7"):
        env.step({"robot_0": 1, "robot_7": 1})


def test_overrides_compose_the_real_conf():
    env = parallel_env(overrides=["scenario=extended", "targets=evasive"])
    assert env.possible_agents == [f"robot_{i}" for i in range(12)]
    assert env.cfg.targets.motion == "evasive"
    env.reset(seed=1)
    assert len(env.agents) == 12


def test_adjust_modes_config_still_gives_the_weight_choice():
    env = parallel_env(Config(mode=AdjustMode(name="all", ratio=0.8), steps=5))
    assert env.action_space("robot_0").n == 3


def test_the_independent_q_example_runs_against_the_env_api(capsys):
    from museum.pipelines.independent_q import main

    main(["--episodes", "2", "--decision-steps", "20", "steps=3000"])
    lines = capsys.readouterr().out.splitlines()
    rows = [line.split() for line in lines[1:3]]
    cfg = Config(mode=LearnMode(), steps=3000)
    for k, row in enumerate(rows):  # the built-in learner's columns are museum.run's episodes
        assert float(row[2]) == pytest.approx(run_episode(cfg, k).metrics["waste_pct"], abs=0.05)
        assert 0.0 <= float(row[1]) <= 100.0
    assert lines[-2].startswith("mean env Q: waste") and lines[-1].startswith("mean learn: waste")


def test_rerun_render_mode_logs_every_step(tmp_path):
    import re
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import rerun as rr

    rec = rr.RecordingStream("museum_env_test")
    with rec:
        rec.save(tmp_path / "env.rrd")
        env = parallel_env(Config(mode=ApfMode(), steps=6), render_mode="rerun", decision_steps=2)
        env.reset(seed=0)
        while env.agents:
            env.step(dict.fromkeys(env.agents, 1))
    rec.flush()
    rerun = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    dump = subprocess.run([rerun, "rrd", "print", "-vvv", str(tmp_path / "env.rrd")], capture_output=True,
                          text=True, timeout=120).stdout  # fmt: skip
    for entity in ("/world/robots", "/world/targets"):  # one chunk each with a row per env step (2, 4, 6)
        assert re.search(rf"with 3 rows \([^)]*\) - {entity} -", dump), entity


def test_the_readme_example_runs(capsys):
    from pathlib import Path

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    block = readme.split("**Other learners on the same world**")[1].split("```python\n")[1].split("```")[0]
    exec(compile(block, "README.md", "exec"), {})
    waste = float(capsys.readouterr().out.strip())
    assert 0.0 <= waste <= 100.0


def test_bad_reset_and_step_arguments_are_named():
    from museum.config import Config, LearnMode
    from museum.env import parallel_env

    env = parallel_env(cfg=Config(mode=LearnMode(), steps=300))
    env.reset(seed=0)
    for call, needle in (
        (lambda: env.reset(options=[1]), "reset options=[1]"),
        (lambda: env.step(None), "step(None)"),
        (lambda: env.step([0, 1]), "step([0, 1])"),
    ):
        with pytest.raises(ValueError, match=re.escape(needle)):
            call()


def test_a_cfg_changed_after_the_env_was_made_is_checked_and_refused():
    from museum.config import Config, ConfigError, LearnMode
    from museum.env import parallel_env

    env = parallel_env(cfg=Config(mode=LearnMode(), steps=300))
    env.reset(seed=0)
    env.cfg.steps = -5
    with pytest.raises(ConfigError, match="steps=-5"):
        env.reset(seed=0)
    env.cfg.steps = 500
    with pytest.raises(ValueError, match="steps 300 -> 500"):
        env.reset(seed=0)
    env.cfg.steps = 300
    env.reset(seed=0)  # as made: fine again


@pytest.mark.parametrize("action_type", ["discrete", "velocity"])
@pytest.mark.parametrize("observation_type", ["paper", "local"])
@pytest.mark.filterwarnings("ignore:museum env. render_mode='human' needs a display")
def test_pettingzoo_render_test_passes_for_every_render_mode(monkeypatch, action_type, observation_type):
    from pettingzoo.test import render_test

    monkeypatch.delenv("DISPLAY", raising=False)  # headless here: human says so and draws nothing
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)

    def make(render_mode=None):
        return parallel_to_aec(parallel_env(Config(mode=LearnMode(), **SMALL), action_type=action_type,
                                            observation_type=observation_type, render_mode=render_mode))  # fmt: skip

    render_test(make)


def test_human_rendering_without_a_display_says_so_once_and_names_the_alternatives(monkeypatch):
    import warnings

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = parallel_env(Config(mode=LearnMode(), **SMALL), render_mode="human")
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert env.render() is None and env.render() is None
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and "needs a display" in said[0] and "rgb_array" in said[0] and "rerun" in said[0]
