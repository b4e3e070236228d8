"""The four mechanisms of docs/model.md's mechanism study (M1 inertia, M2 body contact, M3 first-arrival
credit, M4 speed-dependent decision timing): their physics on hand-built scenes in both twins, the twins
equal on random inputs and over whole episodes, and every one off by default."""

import math

import numpy as np
import pytest

from museum.config import BehaviourConfig, Config, ConfigError, LearnConfig, LearnMode, TeamConfig
from museum.model import kernel as K
from museum.model import reference as R
from museum.model.episode import Scene, kernel_params, new_memory, run_episode
from museum.model.kernel_data import DECISION_COLUMN, new_sensing
from tests.model.test_kernel import SHORT, reference_run
from tests.model.test_twins import TRIG, random_scene, twins


def params(**fields):
    return kernel_params(Config(mode=LearnMode()))._replace(**fields)


def scene_of(robots, targets=((3.5, 3.5),), headings=None):
    n_r = len(robots)
    return Scene(
        robot_xy=np.array(robots, dtype=float),
        target_xy=np.array(targets, dtype=float),
        target_heading=np.zeros(len(targets)),
        wander_heading=np.array(headings if headings is not None else [0.0] * n_r, dtype=float),
        exhibits=np.empty((0, 2)),
        target_goal=np.zeros(len(targets), dtype=np.int64),
    )


def test_every_mechanism_is_off_by_default():
    p = kernel_params(Config(mode=LearnMode()))
    assert (p.max_accel, p.max_turn_rate, p.contact_push, p.credit_first, p.reselect_speed_exponent) == (
        0.0, 0.0, False, False, 0.0,
    )  # fmt: skip


# --- M1 inertia ------------------------------------------------------------------------------------------


def both_inertia(p, heading, velocity, wanted):
    """One inertia step of a lone robot in both twins: (kernel (vx, vy, heading), reference's)."""
    fast, ref, _ = twins(p, scene_of([(2.0, 2.0)], headings=[heading]), 0)
    fast.velocity[0] = velocity
    ref.velocities[0] = list(velocity)
    v_fast = K.inertia(wanted[0], wanted[1], 0, fast, p)
    v_ref = ref.inertia(0, *wanted)
    return (*v_fast, fast.body_heading[0]), (*v_ref, ref.body_heading[0])


def test_inertia_turns_at_the_bounded_rate_and_drives_along_its_heading():
    p = params(max_accel=0.4, max_turn_rate=math.pi / 2)
    # at rest facing east, wanted 0.2 m/s north: turns pi/20 (pi/2 rad/s x 0.1 s); the wanted speed times
    # cos(9 pi / 20) = 0.0313 is below the 0.04 the acceleration allows
    for vx, vy, h in both_inertia(p, 0.0, (0.0, 0.0), (0.0, 0.2)):
        assert h == pytest.approx(math.pi / 20, abs=1e-15)
        assert math.hypot(vx, vy) == pytest.approx(0.2 * math.cos(9 * math.pi / 20), abs=1e-15)
        assert math.atan2(vy, vx) == pytest.approx(math.pi / 20, abs=1e-12)


def test_inertia_accelerates_by_at_most_max_accel_dt():
    p = params(max_accel=0.4)  # turn unbounded: facing the wanted direction at once
    for vx, vy, h in both_inertia(p, 1.0, (0.0, 0.0), (0.2, 0.0)):
        assert (vx, vy, h) == pytest.approx((0.04, 0.0, 0.0), abs=1e-15)
    # already at 0.1 m/s east, wanted 0.3: 0.1 + 0.04
    for vx, vy, _ in both_inertia(p, 0.0, (0.1, 0.0), (0.3, 0.0)):
        assert (vx, vy) == pytest.approx((0.14, 0.0), abs=1e-15)
    # braking is bounded too: 0.2 east, wanted 0.0 -> 0.16 (the heading stays)
    for vx, vy, h in both_inertia(p, 0.0, (0.2, 0.0), (0.0, 0.0)):
        assert (vx, vy, h) == pytest.approx((0.16, 0.0, 0.0), abs=1e-15)


def test_inertia_facing_away_slows_down_instead_of_reversing():
    p = params(max_accel=0.4, max_turn_rate=math.pi / 4)
    # moving east at 0.2, wanted west: turns pi/40 only, cos(pi - pi/40) < 0 -> goal speed 0, brake 0.04
    for vx, vy, h in both_inertia(p, 0.0, (0.2, 0.0), (-0.2, 0.0)):
        assert abs(h) == pytest.approx(math.pi / 40, abs=1e-15)
        assert math.hypot(vx, vy) == pytest.approx(0.16, abs=1e-15)


def test_inertia_twins_on_random_inputs():
    rng = np.random.default_rng(3)
    for _ in range(300):
        p = params(
            max_accel=float(rng.choice([0.0, rng.uniform(0.05, 2)])), max_turn_rate=rng.uniform(0.1, 7)
        )
        got = both_inertia(p, rng.uniform(-4, 4), tuple(rng.normal(0, 0.2, 2)), tuple(rng.normal(0, 0.2, 2)))
        np.testing.assert_allclose(got[0], got[1], rtol=0, atol=TRIG)


# --- M2 body contact -------------------------------------------------------------------------------------


def both_contact(p, robots, speeds):
    """resolve_contacts on a hand-built scene in both twins: (kernel positions, reference positions)."""
    fast, ref, _ = twins(p, scene_of(robots), 0)
    fast.speed[:] = speeds
    ref.speed = list(speeds)
    K.resolve_contacts(fast, p)
    ref.resolve_contacts()
    return fast.robot_xy, np.array(ref.robots)


def test_contact_pushes_the_slower_robot_further():
    p = params(contact_push=True, contact_exponent=1.0)  # discs of radius 0.05: contact at 0.1 m
    # 0.06 m apart on a horizontal line: overlap 0.04; robot 1 is 30% faster, so robot 0 takes 0.26 / 0.46
    for xy in both_contact(p, [(2.0, 2.0), (2.06, 2.0)], [0.2, 0.26]):
        assert xy[0] == pytest.approx((2.0 - 0.04 * 0.26 / 0.46, 2.0), abs=1e-15)
        assert xy[1] == pytest.approx((2.06 + 0.04 * 0.20 / 0.46, 2.0), abs=1e-15)
        assert math.dist(xy[0], xy[1]) == pytest.approx(0.1, abs=1e-15)


def test_contact_exponent_shapes_the_shares():
    for k, share_0 in ((0.0, 0.5), (2.0, 0.26**2 / (0.2**2 + 0.26**2))):
        p = params(contact_push=True, contact_exponent=k)
        for xy in both_contact(p, [(2.0, 2.0), (2.0, 2.06)], [0.2, 0.26]):
            assert xy[0, 1] == pytest.approx(2.0 - 0.04 * share_0, abs=1e-15)


def test_contact_leaves_apart_robots_alone_and_keeps_bodies_inside_the_walls():
    p = params(contact_push=True)
    for xy in both_contact(
        p, [(2.0, 2.0), (2.1, 2.0), (3.0, 3.0)], [0.2, 0.2, 0.2]
    ):  # touching, not overlapping
        np.testing.assert_array_equal(xy, [(2.0, 2.0), (2.1, 2.0), (3.0, 3.0)])
    # robot 0 against the west wall: it cannot yield, so only robot 1's share is resolved
    for xy in both_contact(p, [(0.05, 2.0), (0.09, 2.0)], [0.2, 0.2]):
        assert xy[0] == pytest.approx((0.05, 2.0), abs=1e-15)
        assert xy[1] == pytest.approx((0.09 + 0.03, 2.0), abs=1e-15)


def test_contact_twins_on_random_crowded_scenes():
    for seed in range(20):
        rng = np.random.default_rng(seed)
        p = params(contact_push=True, contact_exponent=rng.uniform(0, 3), radius=0.3)
        scene = random_scene(rng, int(rng.integers(2, 8)), 1, 2.0)
        speeds = rng.uniform(0.1, 0.3, scene.robot_xy.shape[0])
        fast, ref = both_contact(p, scene.robot_xy, speeds)
        np.testing.assert_array_equal(fast, ref)


# --- M3 first-arrival credit -----------------------------------------------------------------------------


def credit_run(p, observing):
    """Feed both twins' reward terms a hand-made schedule: ``observing[t]`` the robots that observe the
    one target at step t. Returns each twin's per-step TT earners."""
    n_r = 2
    sensing = new_sensing(n_r, 1)
    memory = new_memory(n_r, 16, np.ones(3), 0.0, np.empty((0, 18)), np.random.default_rng(0), n_targets=1,
                        speed_factor=np.ones(n_r))  # fmt: skip
    learner = R.Learner(p, [1.0] * 3, np.zeros((n_r, 16, 3)), np.zeros((n_r, 16), bool),
                        np.full((n_r, 16), -1), np.random.default_rng(0), n_targets=1)  # fmt: skip
    fast, ref = [], []
    for t, who in enumerate(observing):
        for i in range(n_r):
            sensing.seen[i, 0], sensing.seen_d[i, 0] = 0, 0.5  # read only while n_targets[i] says so
            sensing.n_targets[i] = int(i in who)
        sensed = [R.Sensed([0] if i in who else [], [], False, False) for i in range(n_r)]
        K.remember_onsets(t, sensing, memory, p)
        learner.remember_onsets(t, sensed)
        fast.append({i for i in range(n_r) if K.earns_tracking(i, t, sensing, memory, p)})
        ref.append({i for i in range(n_r) if learner.earns_tracking(i, t, sensed[i])})
    return fast, ref


# robot 0 arrives at step 1, robot 1 at step 3; robot 0 leaves at step 6; robot 0 returns at step 8
SCHEDULE = [set(), {0}, {0}, {0, 1}, {0, 1}, {0, 1}, {1}, {1}, {0, 1}, {0, 1}]


def test_first_arrival_credits_only_the_first_observer():
    p = params(credit_first=True, contest_delay=-1)
    expected = [set(), {0}, {0}, {0}, {0}, {0}, {1}, {1}, {1}, {1}]  # after 0 leaves, 1 is the first
    for earners in credit_run(p, SCHEDULE):
        assert earners == expected


def test_contest_delay_lets_a_later_robot_earn_after_it():
    p = params(credit_first=True, contest_delay=2)
    expected = [set(), {0}, {0}, {0}, {0}, {0, 1}, {1}, {1}, {1}, {1}]  # 1 observed 3..5: 2 steps at step 5
    for earners in credit_run(p, SCHEDULE):
        assert earners == expected
    every = [{i for i in who} for who in SCHEDULE]
    for earners in credit_run(params(credit_first=True, contest_delay=0), SCHEDULE):
        assert earners == every  # delay 0: every observer earns, as under 'every'
    for earners in credit_run(params(), SCHEDULE):
        assert earners == every


def test_robots_that_arrive_together_both_earn():
    for earners in credit_run(params(credit_first=True), [{0, 1}, {0, 1}]):
        assert earners == [{0, 1}, {0, 1}]


def test_contest_delay_zero_is_every_over_a_whole_episode(small_cfg):
    cfg = small_cfg("learn", steps=3000, team=TeamConfig(name="heterogeneous", lead_speed_factor=1.3))
    base = run_episode(cfg, 0, record=True)
    cfg.learn = LearnConfig(tracking_credit="first", contest_delay=0)
    zero = run_episode(cfg, 0, record=True)
    np.testing.assert_array_equal(base.trace.decisions, zero.trace.decisions)
    cfg.learn = LearnConfig(tracking_credit="first")
    first = run_episode(cfg, 0, record=True)
    tt = DECISION_COLUMN["reward_tt"]
    assert first.trace.decisions[:, tt].sum() < base.trace.decisions[:, tt].sum()  # less credit handed out


# --- M4 decision timing ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "factor, k, steps", [(1.0, 1.0, 100), (1.3, 1.0, 77), (1.3, 2.0, 59), (1.3, 0.5, 88), (1.3, 0.0, 100),
                         (0.5, 1.0, 200), (1e4, 1.0, 1)],
)  # fmt: skip
def test_reselect_interval_falls_with_speed(factor, k, steps):
    p = params(reselect_steps=100, reselect_speed_exponent=k)
    memory = new_memory(1, 16, np.ones(3), 0.0, np.empty((0, 18)), None, n_targets=1, speed_factor=[factor])
    learner = R.Learner(p, [1.0] * 3, np.zeros((1, 16, 3)), np.zeros((1, 16), bool), np.full((1, 16), -1),
                        None, speed_factor=[factor])  # fmt: skip
    assert K.reselect_interval(0, memory, p) == learner.reselect_interval(0) == steps


def test_faster_robot_decides_more_often_in_an_episode(small_cfg):
    cfg = small_cfg("learn", steps=6000, team=TeamConfig(name="heterogeneous", lead_speed_factor=1.3))
    cfg.learn = LearnConfig(reselect_speed_exponent=2.0)
    timed = run_episode(cfg, 0, record=True).trace.decisions
    robot, step = DECISION_COLUMN["robot"], DECISION_COLUMN["step"]
    # the longest gap between two decisions of a robot is its reselect interval (59 and 100 steps)
    gaps = [np.diff(timed[timed[:, robot] == i, step]).max() for i in (0, 1)]
    assert gaps == [59, 100]


# --- whole episodes: the twins equal with each mechanism on ----------------------------------------------

MECHANISMS = {
    "inertia": dict(behaviour=BehaviourConfig(max_accel=0.4, max_turn_rate=math.pi)),
    "turn_only": dict(behaviour=BehaviourConfig(max_turn_rate=math.pi / 4)),
    "contact": dict(  # no robot repulsion: bodies meet
        behaviour=BehaviourConfig(
            contact_push=True, contact_exponent=2.0, attract_repel_below=0.3, robot_repulsion_gain=0.0
        )
    ),
    "first": dict(learn=LearnConfig(tracking_credit="first", contest_delay=50)),
    "timing": dict(learn=LearnConfig(reselect_speed_exponent=1.0)),
}


@pytest.mark.parametrize("mechanism", sorted(MECHANISMS))
@pytest.mark.parametrize("mode", ["apf", "learn"])
def test_kernel_equals_reference_with_each_mechanism(small_cfg, mechanism, mode):
    cfg = small_cfg(mode, steps=SHORT, team=TeamConfig(name="heterogeneous", lead_speed_factor=1.3),
                    **MECHANISMS[mechanism])  # fmt: skip
    if mechanism == "contact":  # big discs in a small arena, so that bodies touch within the short episode
        cfg.scenario.body_diameter, cfg.scenario.arena = 0.3, 1.2
    fast = run_episode(cfg, 1, record=True)
    xy, txy, observed, weights, learner = reference_run(cfg, 1)
    np.testing.assert_array_equal(fast.trace.observed, observed)
    np.testing.assert_array_equal(fast.trace.weight, weights.astype(np.float32))
    np.testing.assert_allclose(fast.trace.robot_xy, xy.astype(np.float32), rtol=0, atol=1e-6)
    if learner is not None:
        np.testing.assert_array_equal(fast.trace.decisions, np.array(learner.decisions))
    if mechanism == "contact":  # the bodies did touch: some step ends with the two exactly in contact
        gap = np.linalg.norm(xy[:, 0] - xy[:, 1], axis=1)
        assert (np.abs(gap - 0.3) < 1e-9).sum() > 10, gap.min()


def test_a_mechanism_changes_the_episode():
    """Each mechanism on gives another episode than the model without it (it is wired to something)."""
    base = Config(mode=LearnMode(), steps=3000, team=TeamConfig(name="heterogeneous", lead_speed_factor=1.3))
    plain = run_episode(base, 0, record=True).trace
    for name, fields in MECHANISMS.items():
        if name == "contact":
            continue  # discs of 0.1 m seldom touch in 3000 steps of the paper's scene
        other = run_episode(Config(**{**base.__dict__, **fields}), 0, record=True).trace
        assert not np.array_equal(plain.decisions, other.decisions), name


@pytest.mark.parametrize(
    "override, text",
    [
        (dict(behaviour=BehaviourConfig(max_accel=-1.0)), "behaviour.max_accel=-1.0 is out of range"),
        (dict(behaviour=BehaviourConfig(contact_push="yes")), "behaviour.contact_push='yes' is not allowed"),
        (dict(learn=LearnConfig(tracking_credit="last")), "learn.tracking_credit='last'"),
        (dict(learn=LearnConfig(contest_delay=-2)), "learn.contest_delay=-2 is out of range"),
        (dict(learn=LearnConfig(reselect_speed_exponent=float("nan"))), "is not finite"),
    ],
)
def test_bad_mechanism_options_are_named(override, text):
    with pytest.raises(ConfigError, match=text.replace("(", r"\(").replace(".", r"\.")):
        Config(mode=LearnMode(), **override)
