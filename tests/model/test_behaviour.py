"""Behaviour-network terms and controller updates on hand-built scenes, values computed by hand."""

import math

import numpy as np
import pytest

from museum.config import AdjustMode, Config, LearnConfig, LearnMode
from museum.model.episode import kernel_params
from museum.model.kernel import adjust_weight, attraction_profile, repulsion_profile, should_freeze
from museum.model.kernel_data import DECISION_COLUMN
from museum.model.reference import Learner, Sensed, World
from museum.model.states import state_index

LITERAL_LEARNING = LearnConfig(
    time_unit=1.0, freeze_min_updates=0, alpha=0.1
)  # SPEC's numbers, which the hand values use


def params(**mode_kw):
    mode = AdjustMode(**mode_kw) if mode_kw else LearnMode()
    return kernel_params(Config(mode=mode, learn=LITERAL_LEARNING))


@pytest.mark.parametrize(
    "d, expected",
    [(0.05, -1.0), (0.1, -1.0), (0.15, -0.5), (0.2, 0.0), (0.35, 0.5), (0.5, 1.0), (0.9, 1.0)],
)
def test_attraction_profile(d, expected):
    assert attraction_profile(d, 0.1, 0.2, 0.5) == pytest.approx(expected)


@pytest.mark.parametrize("d, expected", [(0.1, 1.0), (0.05, 1.0), (0.8, 0.5), (1.5, 0.0)])
def test_repulsion_profile(d, expected):
    # robot sensing radius 1.5, contact at 0.1: linear from 1 at 0.1 to 0 at 1.5
    assert repulsion_profile(d, 0.1, 1.5, 1.0) == pytest.approx(expected)


def world_with(robots, targets, p):
    return World(p, [0.2] * len(robots), robots, targets, [0.0] * len(targets), [0.0] * len(robots))


def test_force_of_each_term():
    p = params()
    # target 0.35 m east of robot 0 (pull 0.5 * w), robot 1 0.8 m north (push 1 * (1.5-0.8)/1.4 = 0.5 south)
    w = world_with([[2.0, 2.0], [2.0, 2.8]], [[2.35, 2.0]], p)
    sensed = w.sense()
    assert sensed[0].targets == [0] and sensed[0].robots == [1]
    fx, fy = w.force(0, sensed[0], 3.0)
    assert fx == pytest.approx(1.5) and fy == pytest.approx(-0.5)
    # direction law: full speed 0.2 m/s along F
    vx, vy = w.velocity(0, fx, fy)
    assert math.hypot(vx, vy) == pytest.approx(0.2)
    assert vy / vx == pytest.approx(-0.5 / 1.5)


def test_wall_and_wander_terms():
    p = params()
    # 0.15 m from the west wall: push (0.3 - 0.15) / 0.3 = 0.5 east; nothing sensed: wander heading 0 adds 1 east
    w = world_with([[0.15, 2.0]], [[3.9, 3.9]], p)
    sensed = w.sense()
    assert sensed[0].targets == [] and sensed[0].robots == []
    assert w.force(0, sensed[0], 1.0) == pytest.approx((1.5, 0.0))


def test_conflict_and_farther_robot():
    p = params()
    # both robots observe the target; robot 1 is farther from it
    w = world_with([[2.0, 2.0], [2.0, 2.9]], [[2.0, 2.3]], p)
    s = w.sense()
    assert s[0].conflict and s[1].conflict
    assert not s[0].conflict_far and s[1].conflict_far


@pytest.mark.parametrize(
    "decay, recovery, w, conflict, was, expected",
    [
        ("step", "reset", 1.0, True, False, 0.8),
        ("step", "reset", 0.8, True, True, 0.64),
        ("step", "reset", 0.012, True, True, 0.01),  # floor
        ("step", "reset", 0.3, False, True, 1.0),  # recovery
        ("step", "none", 0.3, False, True, 0.3),
        ("event", "reset", 1.0, True, False, 0.8),
        ("event", "reset", 0.8, True, True, 0.8),  # same conflict: no further decrease
    ],
)
def test_adjust_weight_one_step(decay, recovery, w, conflict, was, expected):
    p = params(name="all", ratio=0.8, decay=decay, recovery=recovery, floor=0.01)
    assert adjust_weight(w, conflict, was, p) == pytest.approx(expected)


@pytest.mark.parametrize(
    "q, expected",
    [
        ([10.0, 10.0, 13.9], False),
        ([10.0, 10.0, 14.5], True),
        ([-10.0, -10.0, -6.0], True),
        ([5.0] * 3, False),
    ],
)
def test_freeze_threshold(q, expected):
    assert should_freeze(np.array(q), np.zeros(3, np.int64), 2, 0.0, params()) == expected


def test_freeze_variants():
    q = np.array([10.0, 12.0, 14.5])  # mean 12.17: 14.5 - 12.17 = 2.33 < 3.04; second best 12: 2.5 < 3
    p = kernel_params(
        Config(
            mode=LearnMode(), learn=LearnConfig(freeze_rule="second", freeze_margin=0.2, freeze_min_updates=0)
        )
    )
    assert should_freeze(q, np.ones(3, np.int64), 2, 0.0, p)  # 2.5 > 0.2 * 12
    assert not should_freeze(q, np.ones(3, np.int64), 2, 0.0, params())
    p = kernel_params(Config(mode=LearnMode(), learn=LearnConfig(freeze_min_updates=3)))
    q = np.array([10.0, 10.0, 14.5])
    assert not should_freeze(q, np.array([3, 2, 5]), 2, 0.0, p)  # action 1 updated only twice
    assert should_freeze(q, np.array([3, 3, 5]), 2, 0.0, p)
    p = kernel_params(
        Config(mode=LearnMode(), learn=LearnConfig(freeze_rule="updated", freeze_min_updates=0))
    )
    assert not should_freeze(q, np.ones(3, np.int64), 0, 0.0, p)  # the updated action is not the best
    p = kernel_params(Config(mode=LearnMode(), learn=LearnConfig(freeze_tolerance=0.1, freeze_min_updates=0)))
    assert should_freeze(q, np.ones(3, np.int64), 2, -0.1, p)
    assert not should_freeze(q, np.ones(3, np.int64), 2, 0.11, p)  # the value is still moving


def test_q_update_on_timeout_by_hand():
    """100 steps in (1,1) with a shared target, then the N=100 reselect: one update computed by hand."""
    p = params()
    q = np.full((1, 16, 3), 10.0)
    frozen = np.zeros((1, 16), bool)
    learner = Learner(p, [0.1, 1.0, 3.0], q, frozen, np.full((1, 16), -1), np.random.default_rng(0))
    shared = Sensed(targets=[0], robots=[1], conflict=True, conflict_far=False)
    s11 = state_index(1, 1, 3, 3)
    for t in range(101):
        learner.weight(0, t, s11, shared)
    a = learner.decisions[0][4]
    reward = 100 * (0.005 - 0.01 - 0.1)
    assert learner.decisions[1][14] == pytest.approx(reward)
    assert q[0, s11, int(a)] == pytest.approx(10 + 0.1 * (reward + 0.9 * 10 - 10))  # 8.85
    assert not frozen[0, s11]


def test_state_change_reward_by_hand():
    """(1,1) for steps 1-4, then the robot is lost at step 5: SC = -(0 - 1) * 2 = +2."""
    p = params()
    q = np.full((1, 16, 3), 10.0)
    learner = Learner(
        p, [0.1, 1.0, 3.0], q, np.zeros((1, 16), bool), np.full((1, 16), -1), np.random.default_rng(0)
    )
    shared = Sensed([0], [1], True, False)
    alone = Sensed([0], [], False, False)
    for t in range(5):
        learner.weight(0, t, 5, shared)
    learner.weight(0, 5, 4, alone)
    row = learner.decisions[-1]
    tt, nr, sc, wt, total = (
        row[DECISION_COLUMN[f]] for f in ("reward_tt", "reward_nr", "reward_sc", "reward_wt", "reward")
    )
    assert (tt, nr, sc, wt) == pytest.approx((5 * 0.005, 4 * -0.01, 2.0, 4 * -0.1))
    assert total == pytest.approx(tt + nr + sc + wt)


def test_time_unit_scales_only_the_time_based_rewards():
    p = kernel_params(Config(mode=LearnMode(), learn=LearnConfig(time_unit=100.0)))
    assert (p.reward_track_step, p.reward_near_robot_step, p.reward_waste_step) == pytest.approx(
        (0.5, -1.0, -10.0)
    )
    assert (p.reward_sc_target, p.reward_sc_robot) == (
        0.5,
        2.0,
    )  # the state-change reward counts targets and robots, not time
