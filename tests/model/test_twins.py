"""Each compiled function of museum.model.kernel against its namesake in museum.model.reference, on random inputs.

Exactly equal where both twins do the same IEEE operations; to 1e-12 where a trigonometric function is
involved (numba's and Python's libm may round the last bit differently). Whole episodes are compared in
tests/model/test_kernel.py.
"""

import numpy as np
import pytest

from museum.config import (
    KERNEL_MODES,
    MODE_SCHEMAS,
    TARGET_MOTIONS,
    AdjustMode,
    Config,
    LearnConfig,
    LearnMode,
    TargetsConfig,
)
from museum.model import kernel as K
from museum.model import reference as R
from museum.model.episode import Scene, Streams, kernel_params, new_memory, new_world
from museum.model.kernel_data import new_sensing, stream_state
from museum.model.states import n_states

TRIG = 1e-12


def params(motion="random_walk", **learn):
    return kernel_params(
        Config(mode=LearnMode(), targets=TargetsConfig(motion=motion), learn=LearnConfig(**learn))
    )


def random_scene(rng, n_r, n_t, arena, n_e=0):
    return Scene(
        robot_xy=rng.uniform(0.05, arena - 0.05, (n_r, 2)),
        target_xy=rng.uniform(0.05, arena - 0.05, (n_t, 2)),
        target_heading=rng.uniform(-np.pi, np.pi, n_t),
        wander_heading=rng.uniform(-np.pi, np.pi, n_r),
        exhibits=rng.uniform(0.05, arena - 0.05, (n_e, 2)),
        target_goal=rng.integers(0, max(n_e, 1), n_t).astype(np.int64),
    )


def twins(p, scene, seed):
    """The same scene as the kernel's World and the reference's World, with equal random streams."""

    def streams():
        return Streams(*(np.random.default_rng([seed, k]) for k in range(4)))

    s = streams()
    speed = np.random.default_rng(seed).uniform(0.1, 0.3, scene.robot_xy.shape[0])
    fast = new_world(
        Scene(*(np.array(a, copy=True) for a in (scene.robot_xy, scene.target_xy, scene.target_heading,
                                                  scene.wander_heading, scene.exhibits, scene.target_goal))),
        s, speed,
    )  # fmt: skip
    ref = R.World(p, speed, scene.robot_xy, scene.target_xy, scene.target_heading, scene.wander_heading,
                  scene.exhibits, scene.target_goal)  # fmt: skip
    return fast, ref, streams()


def test_profiles_on_random_distances():
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = params()._replace(
            radius=rng.uniform(0.01, 0.1), attract_repel_below=rng.uniform(0.05, 0.4), attract_full_at=rng.uniform(0.5, 1.0),
            robot_repulsion_gain=rng.uniform(0.5, 3), robot_sense_radius=rng.uniform(1.0, 2.0),
        )  # fmt: skip
        for d in rng.uniform(0, 1.2, 20):
            assert K.attraction_profile(
                d, 2 * p.radius, p.attract_repel_below, p.attract_full_at
            ) == R.attraction_profile(d, p)
            assert K.repulsion_profile(
                d, 2 * p.radius, p.robot_sense_radius, p.robot_repulsion_gain
            ) == R.repulsion_profile(d, p)


def test_adjust_weight_on_random_inputs():
    rng = np.random.default_rng(1)
    for _ in range(500):
        p = kernel_params(
            Config(mode=AdjustMode(name="all", ratio=float(rng.uniform(0.05, 1)), floor=float(rng.uniform(0, 0.5)),
                                   decay=str(rng.choice(["step", "event"])), recovery=str(rng.choice(["reset", "none"]))))
        )  # fmt: skip
        w, c, was = rng.uniform(0, 1), bool(rng.integers(2)), bool(rng.integers(2))
        assert K.adjust_weight(w, c, was, p) == R.adjust_weight(w, c, was, p)


def test_walls_wander_velocity_reflect_on_random_inputs():
    rng = np.random.default_rng(2)
    p = params()
    for _ in range(1000):
        x, y, fx, fy = rng.uniform(0, p.arena), rng.uniform(0, p.arena), rng.normal(), rng.normal()
        assert K.add_walls(fx, fy, x, y, p) == R.add_walls(fx, fy, x, y, p)
        h = rng.uniform(-10, 10)
        np.testing.assert_allclose(K.add_wander(fx, fy, h, p), R.add_wander(fx, fy, h, p), rtol=0, atol=TRIG)
        q = p._replace(full_speed_force=float(rng.choice([0.0, 0.5, 1.0])))
        speed = rng.uniform(0.05, 0.5)
        assert K.velocity(fx, fy, speed, q) == R.velocity(fx, fy, speed, q)
        ox, oy = rng.uniform(-0.5, p.arena + 0.5, 2)
        assert K.reflect(ox, oy, h, 0.05, p.arena - 0.05) == R.reflect(ox, oy, h, 0.05, p.arena - 0.05)


@pytest.mark.parametrize("rule", ["mean", "updated", "second"])
def test_should_freeze_on_random_tables(rule):
    rng = np.random.default_rng(3)
    p = params(freeze_rule=rule, freeze_min_updates=2, freeze_tolerance=0.05)
    outcomes = set()
    for _ in range(2000):
        q = rng.normal(10, 3, 3)
        updates = rng.integers(0, 5, 3)
        updated, change = int(rng.integers(3)), rng.normal(0, 0.1)
        fast = K.should_freeze(q, updates, updated, change, p)
        assert fast == R.should_freeze(q, updates, updated, change, p)
        outcomes.add(fast)
    assert outcomes == {True, False}  # both branches were exercised


def test_select_action_and_state_change_reward_on_random_inputs():
    rng = np.random.default_rng(4)
    p = params()
    for k in range(500):
        q = rng.normal(0, 1, 3)
        frozen = bool(rng.integers(2))
        a = K.select_action(q, frozen, 0.5, stream_state(np.random.default_rng(k)))
        assert a == R.select_action(q, frozen, 0.5, np.random.default_rng(k))
        s0, s1 = rng.integers(0, n_states(p.max_targets_state, p.max_robots_state), 2)
        assert K.state_change_reward(s0, s1, p) == R.state_change_reward(s0, s1, p)


def assert_lists_match(sensing, ref, p, atol=0.0):
    """The kernel's sensing lists hold, in index order, exactly the bodies within each radius of the
    reference's all-pairs distance tables, with the same distances (bit for bit, unless the scenes differ
    by atol: after a step whose trigonometry rounds differently)."""
    n_r, n_t = len(ref.robots), len(ref.targets)

    def check(indices, distances, n, expected):
        assert indices[:n].tolist() == [b for b, _ in expected]
        np.testing.assert_allclose(distances[:n], [d for _, d in expected], rtol=0, atol=atol)

    for i in range(n_r):
        seen = [(j, ref.d_rt[i][j]) for j in range(n_t) if ref.d_rt[i][j] < p.sense_radius]
        near = [(m, ref.d_rr[i][m]) for m in range(n_r) if ref.d_rr[i][m] < p.robot_sense_radius]
        check(sensing.seen[i], sensing.seen_d[i], sensing.n_targets[i], seen)
        check(sensing.near[i], sensing.near_d[i], sensing.n_robots[i], near)
    if p.target_motion == K.EVASIVE:
        for j in range(n_t):
            pursuers = [(i, ref.d_rt[i][j]) for i in range(n_r) if ref.d_rt[i][j] < p.evade_radius]
            check(sensing.pursuers[j], sensing.pursuer_d[j], sensing.n_pursuers[j], pursuers)


def test_sense_and_force_on_random_scenes():
    """Five random scenes in one test, not five tests: sense and force compile once, where tests of their
    own would compile them on each worker that starts one."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        p = params()._replace(arena=3.0)
        n_r, n_t = int(rng.integers(1, 9)), int(rng.integers(1, 5))
        fast, ref, _ = twins(p, random_scene(rng, n_r, n_t, p.arena), seed)
        sensing = new_sensing(n_r, n_t)
        assert K.sense(fast, sensing, p)
        sensed = ref.sense()
        assert_lists_match(sensing, ref, p)
        for i, s in enumerate(sensed):
            where = f"seed {seed}, robot {i}"
            assert sensing.n_targets[i] == len(s.targets) and sensing.n_robots[i] == len(s.robots), where
            assert sensing.conflict[i] == s.conflict and sensing.conflict_far[i] == s.conflict_far, where
            assert sensing.observed[i].tolist() == R.observation_mask(s.targets, sensing.observed.shape[1]), (
                where
            )
            w = rng.uniform(0.1, 3)
            fx, fy = K.force(i, w, fast, sensing, p)
            rx, ry = ref.force(i, s, w)
            np.testing.assert_allclose((fx, fy), (rx, ry), rtol=0, atol=TRIG, err_msg=where)  # wander: a cos
            if s.targets:  # no trig term: exact
                assert (fx, fy) == (rx, ry), where


@pytest.mark.parametrize("motion", ["random_walk", "evasive"])
def test_sense_and_force_through_a_grid_of_cells(motion):
    """150 robots and 40 targets in a 12 m arena: the kernel senses through a 7 x 7 grid of cells, and
    still lists exactly what the reference's all pairs find, in index order, so every force is the
    reference's, bit for bit (its terms summed in the same order)."""
    p = params(motion)._replace(arena=12.0, evade_radius=1.2)
    assert K.grid_side(190, p) == 7
    for seed in range(3):
        rng = np.random.default_rng(seed)
        fast, ref, _ = twins(p, random_scene(rng, 150, 40, p.arena), seed)
        sensing = new_sensing(150, 40)
        assert K.sense(fast, sensing, p)
        sensed = ref.sense()
        assert_lists_match(sensing, ref, p)
        assert max(sensing.n_robots) >= 4 and max(sensing.n_targets) >= 2  # sums of several terms
        for i, s in enumerate(sensed):
            assert (sensing.conflict[i], sensing.conflict_far[i]) == (s.conflict, s.conflict_far)
            if s.targets:
                assert K.force(i, 1.3, fast, sensing, p) == ref.force(i, s, 1.3)
        for j in range(40 if motion == "evasive" else 0):  # pursuers are listed for evasive targets only
            assert K.evasion(j, fast, sensing, p) == ref.evasion(j)


@pytest.mark.parametrize("motion", TARGET_MOTIONS)
def test_one_step_of_motion_on_random_scenes(motion):
    for seed in range(10):
        rng = np.random.default_rng(seed)
        p = params(motion)._replace(arena=2.0, evade_radius=0.8, dwell_mean=0.3, target_speed=0.3)
        n_r, n_t = int(rng.integers(1, 6)), int(rng.integers(1, 5))
        fast, ref, streams = twins(p, random_scene(rng, n_r, n_t, p.arena, n_e=4), seed)
        sensing = new_sensing(n_r, n_t)
        for _ in range(30):  # a few steps, so that waypoint targets arrive, dwell and leave
            assert K.sense(fast, sensing, p)
            ref.sense()
            assert_lists_match(sensing, ref, p, atol=TRIG)
            v = rng.normal(0, 0.3, (n_r, 2))
            for i in range(n_r):
                K.move_robot(i, v[i, 0], v[i, 1], fast, p)
                ref.move_robot(i, v[i, 0], v[i, 1], streams.wander)
            K.move_targets(fast, sensing, p)
            ref.move_targets(streams.targets)
            np.testing.assert_allclose(fast.robot_xy, np.array(ref.robots), rtol=0, atol=TRIG)
            np.testing.assert_allclose(fast.target_xy, np.array(ref.targets), rtol=0, atol=TRIG)
            np.testing.assert_allclose(fast.target_heading, ref.target_heading, rtol=0, atol=TRIG)
            np.testing.assert_array_equal(fast.target_dwell, ref.target_dwell)
            np.testing.assert_array_equal(fast.target_goal, ref.target_goal)


@pytest.mark.parametrize("mode", KERNEL_MODES)  # every compiled controller (museum.config.MODE_SCHEMAS)
def test_controllers_on_a_random_sequence_of_sensings(mode):
    """Both twins' controllers, fed the same random sensings step by step, give the same weights (and the
    learner the same Q tables and decisions)."""
    rng = np.random.default_rng(5)
    schema = MODE_SCHEMAS[mode](name=mode)
    if isinstance(schema, AdjustMode):
        schema.ratio = 0.7
    cfg = Config(mode=schema, learn=LearnConfig(reselect_steps=7, freeze_min_updates=1))
    p = kernel_params(cfg)
    n_r, n_s = 3, n_states(p.max_targets_state, p.max_robots_state)
    weights = np.array([0.1, 1.0, 3.0])
    memory = new_memory(
        n_r,
        n_s,
        weights,
        10.0,
        np.empty((4000, K.N_DECISION_FIELDS + 3)),
        np.random.default_rng(9),
        n_targets=1,
        speed_factor=np.ones(n_r),
    )
    tables = dict(action_weights=weights, q=np.full((n_r, n_s, 3), 10.0), frozen=np.zeros((n_r, n_s), bool),
                  freeze_step=np.full((n_r, n_s), -1), rng=np.random.default_rng(9))  # fmt: skip
    ref = R.make_controller(mode, p, n_r, tables)
    sensing = new_sensing(n_r, 1)
    for t in range(600):
        for i in range(n_r):
            nt, nr = int(rng.integers(0, 3)), int(rng.integers(0, 3))
            conflict = bool(nt and nr and rng.integers(2))
            far = conflict and bool(rng.integers(2))
            sensing.n_targets[i], sensing.n_robots[i] = nt, nr
            sensing.conflict[i], sensing.conflict_far[i] = conflict, far
            state = K.state_index(nt, nr, p.max_targets_state, p.max_robots_state)
            s = R.Sensed(list(range(nt)), list(range(nr)), conflict, far)
            memory.weight[i] = K.controller_weight(i, t, state, sensing, memory, p)
            assert memory.weight[i] == ref.weight(i, t, state, s)
    if mode == "learn":
        np.testing.assert_array_equal(memory.q, ref.q)
        np.testing.assert_array_equal(memory.decisions[: memory.n_decisions[0]], np.array(ref.decisions))
        assert memory.frozen.any() and memory.n_decisions[0] > 300


def test_the_twins_share_the_names_of_their_functions():
    """Every behaviour function of the kernel has a namesake in the reference (module or World/Learner)."""
    names = ["attraction_profile", "repulsion_profile", "adjust_weight", "should_freeze", "select_action",
             "state_change_reward", "add_walls", "add_wander", "velocity", "reflect", "wrap_angle"]  # fmt: skip
    methods = ["measure_distances", "sense_robot", "sense", "add_attraction", "add_repulsion", "force",
               "move_robot", "advance_target", "random_walk_target", "straight_target", "evasion",
               "evasive_target", "waypoint_target", "move_targets", "inertia", "drive", "push_apart",
               "resolve_contacts"]  # fmt: skip
    learner = ["accumulate_rewards", "q_update", "decide", "record_decision", "remember_onsets", "earns_tracking",
               "reselect_interval"]  # fmt: skip
    for name in names + methods + learner:
        assert hasattr(K, name), name
    for name in names:
        assert callable(getattr(R, name)), name
    for name in methods:
        assert callable(getattr(R.World, name)), name
    for name in learner:
        assert callable(getattr(R.Learner, name)), name


def test_observation_masks_of_many_targets_take_several_words():
    """Past 32 targets a robot's mask takes more uint32 words: bit j % 32 of word j // 32 (both twins)."""
    rng = np.random.default_rng(8)
    for n_t in (31, 32, 33, 64, 65, 100):
        p = params()._replace(arena=3.0, sense_radius=1.0)
        fast, ref, _ = twins(p, random_scene(rng, 4, n_t, p.arena), 0)
        sensing = new_sensing(4, n_t)
        while not K.sense(fast, sensing, p):  # past 32 targets in view the seen lists need more room
            sensing = K.grown(sensing)
        sensed = ref.sense()
        assert sensing.observed.shape == (4, -(-n_t // 32))
        for i, s in enumerate(sensed):
            expected = [
                sum(1 << (j % 32) for j in s.targets if j // 32 == w)
                for w in range(sensing.observed.shape[1])
            ]
            assert sensing.observed[i].tolist() == R.observation_mask(s.targets, len(expected)) == expected
            assert s.targets and max(s.targets) >= 0  # every robot senses something in this crowded arena
        assert any(j >= 32 for s in sensed for j in s.targets) == (n_t > 32)


@pytest.mark.parametrize("shared", [3, 35, 70])
def test_a_conflict_over_a_target_in_any_word_of_the_masks(shared):
    """Two robots 0.5 m apart and 72 targets, of which only target ``shared`` is within sense_r of both (0.2
    m from robot 0, 0.3 m from robot 1) and target 71 of robot 1 alone: both are in conflict, and only robot
    1 is the farther, whichever of the masks' three words holds the shared target (the kernel finds
    conflicts where two robots' masks overlap, then measures only those)."""
    p = params()._replace(arena=6.0, sense_radius=1.0, robot_sense_radius=1.5)
    robots = np.array([[1.0, 1.0], [1.5, 1.0]])
    targets = np.tile([5.5, 5.5], (72, 1))
    targets[shared] = [1.2, 1.0]
    targets[71] = [2.2, 1.0]  # 0.7 m from robot 1, 1.2 m from robot 0: no conflict over it
    scene = Scene(robots, targets, np.zeros(72), np.zeros(2), np.zeros((0, 2)), np.zeros(72, np.int64))
    fast, ref, _ = twins(p, scene, 0)
    sensing = new_sensing(2, 72)
    assert K.sense(fast, sensing, p)
    sensed = ref.sense()
    assert [s.targets for s in sensed] == [[shared], [shared, 71]]
    assert sensing.conflict.tolist() == [s.conflict for s in sensed] == [True, True]
    assert sensing.conflict_far.tolist() == [s.conflict_far for s in sensed] == [False, True]
