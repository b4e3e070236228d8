"""The compiled loop equals its readable reference; episodes are reproducible and pair across modes."""

import dataclasses

import numpy as np
import pytest

from museum.config import KERNEL_MODES, TARGET_MOTIONS, LearnConfig, TargetsConfig
from museum.model.episode import Trace, run_episode
from museum.model.kernel_data import EVASIVE, LEARN
from museum.model.metrics import episode_metrics
from museum.model.reference import episode_twin, run_reference
from tests.conftest import EXTENDED

SHORT = 300
"""steps of the exact whole-episode comparison: short enough that floating-point noise in libm (a 1e-16
difference in one cos) cannot grow into a different observation; long runs are compared statistically"""


def reference_run(cfg, k):
    """The readable twin over a whole episode of cfg: (robot xy, target xy, observed, weights, learner)."""
    p, world, controller, streams = episode_twin(cfg, k)
    learner = controller if p.mode == LEARN else None
    xy, txy, observed, weights = run_reference(
        p, cfg.steps, world, controller, streams.wander, streams.targets
    )
    return xy, txy, observed, weights, learner


def config_of(small_cfg, mode, extended=False, motion="random_walk", steps=SHORT):
    variants = mode == "learn_variants"
    cfg = small_cfg(
        "learn" if variants else mode, steps=steps, **({"scenario": EXTENDED} if extended else {})
    )
    cfg.targets = TargetsConfig(motion=motion)
    if variants:  # the options beyond the paper's rule must match too
        cfg.learn = LearnConfig(
            freeze_rule="second", freeze_min_updates=2, gamma_steps=100, freeze_margin=0.1
        )
    return cfg


@pytest.mark.parametrize("mode", [*KERNEL_MODES, "learn_nc", "learn_variants"])  # every compiled controller
@pytest.mark.parametrize("extended", [False, True])
def test_kernel_equals_reference_over_a_short_episode(small_cfg, mode, extended):
    cfg = config_of(small_cfg, mode, extended)
    fast = run_episode(cfg, 1, record=True)
    xy, txy, observed, weights, learner = reference_run(cfg, 1)
    np.testing.assert_array_equal(fast.trace.observed, observed)
    np.testing.assert_array_equal(fast.trace.weight, weights.astype(np.float32))
    np.testing.assert_allclose(fast.trace.robot_xy, xy.astype(np.float32), rtol=0, atol=1e-6)
    np.testing.assert_allclose(fast.trace.target_xy, txy.astype(np.float32), rtol=0, atol=1e-6)
    if learner is not None:
        assert len(learner.decisions) > 5
        np.testing.assert_array_equal(fast.trace.decisions, np.array(learner.decisions))
        np.testing.assert_array_equal(fast.q, learner.q)
    assert fast.metrics == pytest.approx(episode_metrics(observed, cfg.scenario.n_targets))


@pytest.mark.parametrize("motion", TARGET_MOTIONS)
@pytest.mark.parametrize("mode", ["apf", "selective", "learn"])
def test_every_target_model_equals_its_reference(small_cfg, motion, mode):
    cfg = config_of(small_cfg, mode, extended=True, motion=motion)
    fast = run_episode(cfg, 2, record=True)
    xy, txy, observed, _, _ = reference_run(cfg, 2)
    np.testing.assert_allclose(fast.trace.target_xy, txy.astype(np.float32), rtol=0, atol=1e-6)
    np.testing.assert_allclose(fast.trace.robot_xy, xy.astype(np.float32), rtol=0, atol=1e-6)
    np.testing.assert_array_equal(fast.trace.observed, observed)
    moved = np.abs(np.diff(txy, axis=0)).sum(axis=(1, 2))
    assert (moved > 0).mean() > 0.5  # the targets do move


@pytest.mark.slow
@pytest.mark.parametrize("mode", KERNEL_MODES)
def test_long_episodes_agree_statistically(small_cfg, mode):
    """Over long episodes the twins may part by rounding (libm); their metrics must still agree: the
    mean of each metric over 6 seeds within 3 standard errors of the difference plus 1 point."""
    fast, slow = [], []
    for k in range(6):
        cfg = config_of(small_cfg, mode, steps=6000)
        fast.append(run_episode(cfg, k).metrics)
        _, _, observed, _, _ = reference_run(cfg, k)
        slow.append(episode_metrics(observed, cfg.scenario.n_targets))
    for name in ("track_pct", "waste_pct"):
        a = np.array([m[name] for m in fast])
        b = np.array([m[name] for m in slow])
        se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        assert abs(a.mean() - b.mean()) <= 3 * se + 1.0, (name, a, b)


def assert_same_traces(a: Trace, b: Trace) -> None:
    """Every array of two episodes' traces equal, bit for bit."""
    for f in dataclasses.fields(Trace):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name))


def test_same_seed_same_episode(small_cfg):
    cfg = small_cfg("learn", steps=3000)
    a, b = run_episode(cfg, 4, record=True), run_episode(cfg, 4, record=True)
    assert_same_traces(a.trace, b.trace)
    assert a.metrics == b.metrics
    c = run_episode(cfg, 5, record=True)
    assert not np.array_equal(a.trace.target_xy, c.trace.target_xy)


# evasive targets react to the robots, which differ by mode (their stream is pinned below)
@pytest.mark.parametrize("motion", [m for m in TARGET_MOTIONS if m != "evasive"])
def test_every_mode_sees_the_same_targets(small_cfg, motion):
    traces = [
        run_episode(config_of(small_cfg, m, motion=motion, steps=3000), 2, record=True).trace
        for m in KERNEL_MODES
    ]
    for t in traces[1:]:
        np.testing.assert_array_equal(t.target_xy, traces[0].target_xy)
        np.testing.assert_array_equal(t.robot_xy[0], traces[0].robot_xy[0])  # same start
    apf, learn = traces[KERNEL_MODES.index("apf")], traces[KERNEL_MODES.index("learn")]
    assert not np.array_equal(apf.robot_xy, learn.robot_xy)  # but the robots differ


def test_evasive_targets_share_the_random_walks_stream(small_cfg):
    """Common random numbers: an evasive target that never senses a robot walks exactly the random walk,
    draw for draw; one that does flee leaves it."""
    walk = run_episode(config_of(small_cfg, "apf", motion="random_walk", steps=3000), 2, record=True).trace
    blind = config_of(small_cfg, "apf", motion="evasive", steps=3000)
    blind.targets.evade_radius = 1e-9
    np.testing.assert_array_equal(run_episode(blind, 2, record=True).trace.target_xy, walk.target_xy)
    fleeing = run_episode(config_of(small_cfg, "apf", motion="evasive", steps=3000), 2, record=True).trace
    assert not np.array_equal(fleeing.target_xy, walk.target_xy)


def test_metrics_on_a_scripted_trajectory():
    # 4 steps, 3 robots, 2 targets; bit j = robot observes target j
    observed = np.array(
        [[0b01, 0b01, 0b00], [0b01, 0b10, 0b00], [0b00, 0b00, 0b00], [0b11, 0b10, 0b10]], np.uint32
    )
    m = episode_metrics(observed, 2)
    assert m["track_pct"] == pytest.approx(100 * (0.5 + 1.0 + 0.0 + 1.0) / 4)
    assert m["waste_pct"] == pytest.approx(100 * 2 / 4)  # steps 0 and 3
    assert m["tracked_targets"] == pytest.approx((1 + 2 + 0 + 2) / 4)
    assert m["busy_robots"] == pytest.approx((2 + 2 + 0 + 3) / 4)


@pytest.mark.parametrize("mode", ["all", "learn"])
def test_chunked_episode_equals_one_call(small_cfg, monkeypatch, mode):
    """Running the loop in chunks (so signals are handled between them) changes nothing, bit for bit."""
    import museum.model.episode as ep

    cfg = small_cfg(mode, steps=1500)
    whole = run_episode(cfg, 0, record=True)
    monkeypatch.setattr(ep, "CHUNK_BODY_STEPS", 7 * 3)  # 7 steps per call at 2 robots, 1 target
    assert ep.chunk_steps(2, 1) == 7
    chunked = run_episode(cfg, 0, record=True)
    assert_same_traces(whole.trace, chunked.trace)
    np.testing.assert_array_equal(whole.q, chunked.q)
    assert whole.metrics == chunked.metrics


def test_grid_placement_draws_exactly_what_the_all_pairs_scan_drew():
    from museum.model.episode import PlacementGrid, place_bodies

    def all_pairs(rng, n, arena, diameter, placed):
        out = np.empty((n, 2))
        for i in range(n):
            while True:
                xy = rng.uniform(diameter / 2, arena - diameter / 2, size=2)
                if all(np.hypot(*(xy - other)) >= diameter for other in placed):
                    break
            placed.append(xy)
            out[i] = xy
        return out

    for seed in range(3):
        want = all_pairs(np.random.default_rng(seed), 300, 2.5, 0.1, [])
        got = place_bodies(np.random.default_rng(seed), 300, 2.5, 0.1, PlacementGrid(0.1))
        np.testing.assert_array_equal(got, want)


def test_a_crowded_arena_fails_placement_with_a_message():
    from museum.config import ConfigError
    from museum.model.episode import PlacementGrid, place_bodies

    with pytest.raises(ConfigError, match="too crowded"):
        place_bodies(np.random.default_rng(0), 200, 1.0, 0.1, PlacementGrid(0.1))


def test_memory_estimate_by_hand(small_cfg):
    from museum.model.episode import memory_estimate
    from museum.model.kernel_data import N_DECISION_FIELDS

    cfg = small_cfg("learn", steps=1000)
    n_s = 16
    # the sensing scratch of 2 robots and 1 target: cells, cell starts (4 = 2 + 1 + 1 entries), bodies by
    # cell, the seen and near lists (room 1 each: 1 target, 1 other robot) and pursuers
    # (room 2), need (3), each list's radius and threshold (3 x 2), the counts, the conflict flags, one mask
    # word per robot, the observer count and the force on each robot; then 200 bytes a robot
    sensing = (
        (16 + 32 + 16)
        + (8 + 32 + 8)
        + 2 * 16
        + 2 * 16
        + (2 * 8 + 2 * 8 + 8)
        + 24
        + 48
        + 2 * 16
        + 2 * 2
        + 8
        + 8
        + 2 * 16
    )
    kernel = sensing + 200 * 2
    tables = 2 * n_s * (17 + 16 * 3)
    assert memory_estimate(cfg, record=False) == kernel + tables
    per_step = 2 * 17 + 8
    assert (
        memory_estimate(cfg, record=True)
        == kernel + tables + 2 * 1000 * per_step + 1000 * 2 * (N_DECISION_FIELDS + 3) * 8
    )


def test_the_state_formula_by_hand_and_compiled():
    from museum.model import kernel, states

    assert states.state_index(1, 1, 3, 3) == 5 and states.state_index(7, 9, 3, 3) == 15
    assert states.state_counts(14, 3) == (3, 2) and states.n_states(3, 3) == 16
    for t in range(6):
        for r in range(6):
            assert kernel.state_index(t, r, 3, 4) == states.state_index(t, r, 3, 4)
            assert kernel.state_counts(states.state_index(t, r, 3, 4), 4) == states.state_counts(
                states.state_index(t, r, 3, 4), 4
            )


def test_decision_column_constants_name_their_fields():
    from museum.model import kernel_data

    for name, column in kernel_data.DECISION_COLUMN.items():
        assert getattr(kernel_data, f"D_{name.upper()}") == column, name


def test_more_than_32_targets_equal_the_reference_and_recompute_from_the_masks(small_cfg):
    """40 targets: two mask words per robot; the kernel equals its twin and its metric sums equal the
    metrics recomputed from the masks."""
    from museum.config import ScenarioConfig

    cfg = small_cfg(
        "apf", steps=SHORT, scenario=ScenarioConfig(name="crowd", arena=6.0, n_robots=6, n_targets=40)
    )
    fast = run_episode(cfg, 0, record=True)
    _, _, observed, _, _ = reference_run(cfg, 0)
    assert fast.trace.observed.shape == (SHORT, 6, 2) and (fast.trace.observed[:, :, 1] != 0).any()
    np.testing.assert_array_equal(fast.trace.observed, observed)
    assert fast.metrics == pytest.approx(episode_metrics(fast.trace.observed, 40), abs=1e-12)


# --- the cell list -----------------------------------------------------------------------------------------


def crowd(n_robots, n_targets, arena):
    from museum.config import ScenarioConfig

    return ScenarioConfig(name="crowd", arena=arena, n_robots=n_robots, n_targets=n_targets)


@pytest.mark.parametrize("motion", ["random_walk", "evasive"])
@pytest.mark.parametrize("n_robots", [48, 96])
def test_cell_list_episodes_equal_the_all_pairs_reference(small_cfg, motion, n_robots):
    """At 48 and 96 robots (a 7 x 7 and a 10 x 10 grid of cells) the kernel equals its all-pairs twin: the
    sensing lists are complete and their sums run in index order."""
    from museum.config import density_scenario
    from museum.model import kernel

    cfg = small_cfg("learn", steps=150, scenario=density_scenario(n_robots))
    cfg.targets = TargetsConfig(motion=motion)
    from museum.model.episode import kernel_params

    p = kernel_params(cfg)
    assert kernel.grid_side(n_robots + n_robots // 4, p) == {48: 7, 96: 10}[n_robots]
    fast = run_episode(cfg, 0, record=True)
    xy, txy, observed, weights, learner = reference_run(cfg, 0)
    np.testing.assert_array_equal(fast.trace.observed, observed)
    np.testing.assert_array_equal(fast.trace.weight, weights.astype(np.float32))
    np.testing.assert_allclose(fast.trace.robot_xy, xy.astype(np.float32), rtol=0, atol=1e-6)
    np.testing.assert_array_equal(fast.trace.decisions, np.array(learner.decisions))


def record_needs(patch) -> list[list[int]]:
    """Spy on ``kernel.grown`` through ``patch`` (a monkeypatch): the list it returns gets the seen, near
    and pursuers need of every step that outgrew its room."""
    from museum.model import kernel

    needs = []
    patch.setattr(kernel, "grown", lambda s, f=kernel.grown: needs.append(s.need.tolist()) or f(s))
    return needs


def run_from_room_one(cfg, monkeypatch):
    """Episode 0 of ``cfg`` with every sensing list starting with room for one entry: its trace, and the
    longest seen, near and pursuers list a step needed."""
    from museum.model import kernel_data

    needs = record_needs(monkeypatch)
    monkeypatch.setattr(kernel_data, "INITIAL_CAPACITY", 1)
    return run_episode(cfg, 0, record=True).trace, np.array(needs).max(axis=0)


@pytest.mark.parametrize("motion", ["random_walk", "evasive"])
def test_lists_filled_through_the_grid_grow_from_room_one_and_change_nothing(small_cfg, monkeypatch, motion):
    """48 robots on a 7 x 7 grid of cells, every list starting with room for one entry: the grid's walk
    (each robot pair found once, from either side, and written into both lists) outgrows the room, the
    step is run again with more, and the episode equals the one with room enough from the start."""
    from museum.config import density_scenario
    from museum.model import kernel
    from museum.model.episode import kernel_params

    cfg = small_cfg("learn", steps=150, scenario=density_scenario(48))
    cfg.targets = TargetsConfig(motion=motion)
    assert kernel.grid_side(48 + 12, kernel_params(cfg)) == 7
    roomy = run_episode(cfg, 0, record=True)
    tight, grew = run_from_room_one(cfg, monkeypatch)
    assert grew[kernel.SEEN] > 1 and grew[kernel.NEAR] > 1
    assert_same_traces(roomy.trace, tight)


@pytest.mark.parametrize("motion", ["random_walk", "evasive"])
def test_lists_that_outgrow_their_room_grow_mid_episode_and_change_nothing(small_cfg, monkeypatch, motion):
    """40 robots and 40 targets in a 2 m arena: every list holds more than the 32 it starts with. The
    episode grows them as it goes and equals the all-pairs twin; starting from room 1 changes nothing."""
    from museum.model import kernel

    cfg = small_cfg("learn", steps=150, scenario=crowd(40, 40, 2.0))
    cfg.targets = TargetsConfig(motion=motion)
    with monkeypatch.context() as patch:
        needs = record_needs(patch)
        fast = run_episode(cfg, 0, record=True)
    assert needs and max(n[kernel.NEAR] for n in needs) > 32  # outgrew the first room of 32
    _, _, observed, weights, learner = reference_run(cfg, 0)
    np.testing.assert_array_equal(fast.trace.observed, observed)
    np.testing.assert_array_equal(fast.trace.weight, weights.astype(np.float32))
    np.testing.assert_array_equal(fast.trace.decisions, np.array(learner.decisions))
    tight, grew = run_from_room_one(cfg, monkeypatch)
    assert (
        grew[kernel.SEEN] > 1
        and grew[kernel.NEAR] > 1
        and (grew[kernel.PURSUERS] > 1) == (motion == "evasive")
    )
    assert_same_traces(fast.trace, tight)


def test_the_grid_by_hand():
    """Cells wider than the largest radius, no more than a cell per body; a body's cell
    (outside the arena: the nearest border cell); the counting sort's cell starts and members."""
    from museum.config import Config, LearnMode
    from museum.model import kernel as K
    from museum.model.episode import kernel_params

    p = kernel_params(Config(mode=LearnMode()))._replace(arena=48.0, sense_radius=1.0, robot_sense_radius=1.5)
    assert K.grid_side(960, p) == 30  # 30^2 <= 960 < 31^2 bodies; the width would allow 31
    assert K.grid_side(15, p) == 1 and K.grid_side(16, p) == 4  # under 4 columns: one cell
    assert K.grid_side(10**6, p) == 31  # 31 cells of 1.548 m: 32 of exactly 1.5 m are not wider than reach
    assert K.grid_side(10**6, p._replace(robot_sense_radius=1.49)) == 32
    assert K.grid_side(10**6, p._replace(target_motion=K.EVASIVE, evade_radius=4.0)) == 11
    q = p._replace(arena=3.0)
    inside = [(0.1, 0.1), (2.9, 0.1), (0.1, 2.9), (1.5, 1.5)]
    outside = [(-1.0, -1.0), (9.0, 0.1), (0.1, 9.0)]
    assert [K.cell_of(x, y, 2, 2 / q.arena) for x, y in inside + outside] == [0, 1, 2, 3, 0, 1, 2]
    xy = np.array([[2.9, 2.9], [0.1, 0.1], [2.0, 0.5], [0.2, 0.2], [2.5, 0.4]])
    cell, first, members = np.zeros(5, np.int64), np.zeros(6, np.int64), np.zeros(5, np.int64)
    K.bin_bodies(xy, 2, 2 / q.arena, cell, first, members)
    assert cell.tolist() == [3, 0, 1, 0, 1]
    assert first[:5].tolist() == [0, 2, 4, 4, 5] and members.tolist() == [1, 3, 2, 4, 0]


def test_the_squared_reach_test_agrees_with_the_root_test_at_every_boundary():
    """d2 < reach_squared(r) exactly when sqrt(d2) < r: at the threshold and the ulps around it, for radii
    of every scale, and on random squared distances."""
    import math

    from museum.model import kernel as K

    rng = np.random.default_rng(3)
    radii = [1.0, 1.5, 0.1, 2.0 / 3.0, 1e-5, 1e5, math.pi, *rng.uniform(0.01, 100.0, 200)]
    for r in radii:
        t = K.reach_squared(r)
        near, below, above = [t], t, t
        for _ in range(4):
            below, above = math.nextafter(below, 0.0), math.nextafter(above, math.inf)
            near += [below, above]
        for d2 in [*near, *rng.uniform(0.0, 4.0 * r * r, 50), r * r]:
            assert (d2 < t) == (math.sqrt(d2) < r), (r, d2)
        assert math.sqrt(t) >= r and math.sqrt(math.nextafter(t, 0.0)) < r  # the smallest such value


def test_the_benchs_plain_python_step_is_the_apf_models_step_bit_for_bit():
    """museum.model.python_step, the bench's yardstick, against the readable twin in apf mode, every position of
    every step: 12 robots and 3 targets in 3 m, so that pulls (every branch of the profile), pushes, walls
    and the wander all act."""
    from museum.config import ApfMode, Config, ScenarioConfig
    from museum.model.python_step import plain_episode, python_steps

    scenario = ScenarioConfig(name="extended", arena=3.0, n_robots=12, n_targets=3)
    cfg = Config(mode=ApfMode(), scenario=scenario, steps=SHORT)
    p, world, controller, streams = episode_twin(cfg, 2)
    xy, txy, observed, _ = run_reference(p, SHORT, world, controller, streams.wander, streams.targets)
    seen = observed.any(axis=2)
    assert 0.2 < seen.mean() < 0.9  # robots both see targets (pulls) and wander
    _, plain, wander, targets = plain_episode(cfg, 2)
    for t in range(SHORT):
        np.testing.assert_array_equal(np.column_stack([plain.rx, plain.ry]), xy[t], err_msg=f"step {t}")
        np.testing.assert_array_equal(np.column_stack([plain.tx, plain.ty]), txy[t], err_msg=f"step {t}")
        python_steps(p, 1, plain, wander, targets)


def test_the_plain_python_step_refuses_what_it_does_not_model():
    from museum.config import Config, LearnMode
    from museum.model.episode import kernel_params
    from museum.model.python_step import PlainWorld, python_steps

    p = kernel_params(Config(mode=LearnMode()))
    world = PlainWorld(np.ones((2, 2)), np.zeros(2), np.ones(2), np.ones((1, 2)), np.zeros(1))
    for change in (
        {"target_motion": EVASIVE},
        {"max_accel": 0.5},
        {"max_turn_rate": 1.0},
        {"contact_push": True},
    ):
        with pytest.raises(ValueError, match="random-walk targets"):
            python_steps(p._replace(**change), 1, world, np.random.default_rng(0), np.random.default_rng(1))
