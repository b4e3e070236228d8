"""docs/spec.md rule by rule, on hand-built scenes with values computed by hand, against the readable
reference (``museum.model.reference``); tests/model/test_twins.py holds the compiled kernel equal to it, so a rule
changed in both twins alike fails here. docs/spec.md's table "Rules and the tests that pin them" names
the test of each rule."""

import math

import numpy as np
import pytest

from museum.model.metrics import episode_metrics
from museum.model.reference import Learner, Sensed, World, observation_mask, reflect, select_action, velocity
from tests.model.test_behaviour import params


class Draws:
    """A stand-in for a random stream that returns the given values in turn."""

    def __init__(self, normal=(), uniform=(), random=()):
        self.normal, self.uniform_values, self.random_values = list(normal), list(uniform), list(random)

    def standard_normal(self):
        return self.normal.pop(0)

    def uniform(self, low, high):
        return low + (high - low) * self.uniform_values.pop(0)  # the given values as fractions of the range

    def random(self):
        return self.random_values.pop(0)


def world(robots, targets, p, target_heading=None, wander=None, speed=0.2, **kw):
    return World(p, [speed] * len(robots), robots, targets,
                 target_heading or [0.0] * len(targets), wander or [0.0] * len(robots), **kw)  # fmt: skip


# --- targets: motion and wall reflection -----------------------------------------------------------------


@pytest.mark.parametrize(
    "x, y, h, expected",
    [
        (-0.1, 2.0, math.pi, (0.1, 2.0, 0.0)),  # west wall: x mirrored, heading pi - h
        (4.1, 2.0, 0.0, (3.9, 2.0, math.pi)),  # east wall
        (2.0, -0.1, -math.pi / 2, (2.0, 0.1, math.pi / 2)),  # floor: y mirrored, heading -h
        (2.0, 4.1, math.pi / 2, (2.0, 3.9, -math.pi / 2)),  # ceiling
        (-0.1, -0.2, -3 * math.pi / 4, (0.1, 0.2, -(math.pi + 3 * math.pi / 4))),  # a corner: both
        (1.0, 1.0, 0.3, (1.0, 1.0, 0.3)),  # inside: unchanged
    ],
)
def test_a_target_reflects_off_each_wall_with_its_heading(x, y, h, expected):
    assert reflect(x, y, h, 0.0, 4.0) == pytest.approx(expected)


def test_a_random_walk_target_turns_by_its_noise_then_moves_its_speed_and_reflects():
    p = params()._replace(target_heading_noise=0.1, target_speed=0.1, dt=0.1)
    w = world([[3.0, 3.0]], [[2.0, 0.055]], p, target_heading=[-math.pi / 2])
    w.move_targets(Draws(normal=[0.0]))  # heading -pi/2 + 0.1 * 0: straight down 0.01 m
    # 0.055 - 0.01 = 0.045 is below the body radius 0.05: mirrored to 0.055, heading up
    assert w.targets[0] == pytest.approx([2.0, 0.055]) and w.target_heading[0] == pytest.approx(math.pi / 2)
    w.move_targets(Draws(normal=[2.0]))  # turns by 0.1 * 2 = 0.2 rad
    h = math.pi / 2 + 0.2
    assert w.target_heading[0] == pytest.approx(h)
    assert w.targets[0] == pytest.approx([2.0 + 0.01 * math.cos(h), 0.055 + 0.01 * math.sin(h)])


def test_an_evasive_target_flees_the_robots_within_its_radius_at_its_speed():
    p = params()._replace(target_motion=3, evade_radius=1.0, evade_speed=0.15, target_speed=0.1, dt=0.1)
    w = world([[2.0, 2.0]], [[2.5, 2.0]], p)
    w.measure_distances()
    assert w.evasion(0) == pytest.approx((0.5 / 1.0 / 0.5 * 0.5, 0.0))  # (R - d) / R / d * (t - r)
    w.evasive_target(0, Draws(normal=[0.0]))
    # force 0.5 east: speed 0.15 * min(1, 0.5) = 0.075 m/s along it
    assert w.targets[0] == pytest.approx([2.5 + 0.0075, 2.0]) and w.target_heading[0] == pytest.approx(0.0)


def test_a_waypoint_target_walks_to_its_exhibit_dwells_then_picks_another():
    p = params()._replace(target_speed=0.1, dt=0.1, dwell_mean=1.0)
    w = world([[3.0, 3.0]], [[1.0, 1.0]], p, exhibits=[[1.0, 1.005], [3.0, 3.0], [1.0, 3.0]], target_goal=[0])
    w.waypoint_target(0, Draws(uniform=[0.75], random=[0.5]))  # 0.005 m away: reached this step
    # dwell uniform(0, 2 * 1 s) = 1.5 s = 15 steps; next goal (0 + 1 + int(0.5 * 2)) % 3 = 2
    assert w.targets[0] == [1.0, 1.005] and w.target_dwell[0] == 15 and w.target_goal[0] == 2
    for _ in range(15):
        w.waypoint_target(0, Draws())
    assert w.targets[0] == [1.0, 1.005] and w.target_dwell[0] == 0
    w.waypoint_target(0, Draws())  # 0.01 m towards (1, 3)
    assert w.targets[0] == pytest.approx([1.0, 1.015]) and w.target_heading[0] == pytest.approx(math.pi / 2)


def test_a_straight_target_keeps_its_heading():
    p = params()._replace(target_speed=0.1, dt=0.1)
    w = world([[3.0, 3.0]], [[1.0, 1.0]], p, target_heading=[math.pi / 4])
    w.straight_target(0)
    step = 0.01 / math.sqrt(2)
    assert w.targets[0] == pytest.approx([1.0 + step, 1.0 + step]) and w.target_heading[0] == math.pi / 4


# --- robots: motion, walls, wander ---------------------------------------------------------------------


def test_a_robot_moves_its_velocity_times_dt_and_its_wander_heading_drifts_by_its_noise():
    p = params()._replace(wander_turn_noise=0.05, dt=0.1)
    w = world([[2.0, 2.0]], [[3.9, 3.9]], p, wander=[0.5])
    w.move_robot(0, 0.2, -0.1, Draws(normal=[2.0]))
    assert w.robots[0] == pytest.approx([2.02, 1.99]) and w.wander_heading[0] == pytest.approx(0.5 + 0.1)


@pytest.mark.parametrize(
    "xy, v, expected_xy, expected_h",
    [
        ([0.06, 2.0], (-0.2, 0.0), [0.05, 2.0], math.pi - 0.3),  # west wall: stopped at the body radius
        ([3.94, 2.0], (0.2, 0.0), [3.95, 2.0], math.pi - 0.3),  # east wall
        ([2.0, 0.06], (0.0, -0.2), [2.0, 0.05], -0.3),  # floor: the heading turns to -h
        ([2.0, 3.94], (0.0, 0.2), [2.0, 3.95], -0.3),  # ceiling
    ],
)
def test_a_robot_stopped_by_a_wall_stays_inside_and_turns_its_wander_away(xy, v, expected_xy, expected_h):
    p = params()._replace(wander_turn_noise=0.0, dt=0.1)
    w = world([xy], [[2.0, 2.0]], p, wander=[0.3])
    w.move_robot(0, *v, Draws(normal=[0.0]))
    assert w.robots[0] == pytest.approx(expected_xy) and w.wander_heading[0] == pytest.approx(expected_h)


def test_velocity_is_full_speed_along_the_force_unless_the_force_is_weaker_than_full_speed_force():
    p = params()._replace(full_speed_force=0.0)
    assert velocity(3.0, 4.0, 0.2, p) == pytest.approx((0.12, 0.16))  # 0.2 m/s along (3, 4)
    assert velocity(0.03, 0.04, 0.2, p) == pytest.approx((0.12, 0.16))  # weak: still full speed
    clamped = p._replace(full_speed_force=1.0)  # SPEC: v_max * F / max(|F|, 1)
    assert velocity(0.3, 0.4, 0.2, clamped) == pytest.approx((0.06, 0.08))
    assert velocity(3.0, 4.0, 0.2, clamped) == pytest.approx((0.12, 0.16))
    assert velocity(0.0, 0.0, 0.2, p) == (0.0, 0.0)


# --- sensing -----------------------------------------------------------------------------------------------


def test_targets_are_sensed_within_sense_radius_and_robots_within_robot_radius_strictly():
    p = params()._replace(sense_radius=1.0, robot_sense_radius=1.5)
    # robot 1 at 1.25 m (within 1.5), robot 2 at exactly 1.5 m (not within); target 0 at 0.75, target 1 at 1.0
    w = world([[1.0, 1.0], [2.25, 1.0], [1.0, 2.5]], [[1.0, 1.75], [2.0, 1.0]], p)
    sensed = w.sense()
    assert sensed[0].targets == [0] and sensed[0].robots == [1]  # 1.0 m is not within 1.0
    assert sensed[1].targets == [1] and sensed[1].robots == [0]
    assert sensed[2].targets == [0] and sensed[2].robots == []  # 1.5 m from robot 0: not within 1.5


def test_a_conflict_is_a_sensed_robot_observing_a_target_this_one_observes_and_far_names_the_farther():
    p = params()._replace(sense_radius=1.0, robot_sense_radius=1.5)
    w = world([[1.0, 1.0], [1.6, 1.0]], [[1.5, 1.0]], p)  # target 0.5 m from robot 0, 0.1 m from robot 1
    s0, s1 = w.sense()
    assert s0.conflict and s1.conflict and s0.conflict_far and not s1.conflict_far
    alone = world([[1.0, 1.0], [3.0, 3.0]], [[1.5, 1.0]], p).sense()[0]
    assert not alone.conflict and not alone.conflict_far


def test_the_observation_mask_sets_bit_j_of_word_j_over_32():
    assert observation_mask([0, 2], 1) == [0b101]
    assert observation_mask([1, 33], 2) == [0b10, 0b10]


# --- the learner -------------------------------------------------------------------------------------------


def learner(p, n_robots=2, q=None):
    q = np.zeros((n_robots, 16, 3)) if q is None else q
    frozen = np.zeros(q.shape[:2], dtype=bool)
    return Learner(p, [0.2, 1.0, 3.0], q, frozen, np.full(q.shape[:2], -1), Draws(), n_targets=1)


def test_the_action_is_the_argmax_of_q_plus_uniform_noise_and_greedy_when_frozen():
    values = [1.0, 1.4, 0.9]
    # noise of explore 1: uniform(-1, 1) per action, drawn as fractions 0.5, 0.3, 1.0 -> 0, -0.4, +1
    assert select_action(values, False, 1.0, Draws(uniform=[0.5, 0.3, 1.0])) == (2, True)
    assert select_action(values, False, 1.0, Draws(uniform=[0.5, 0.5, 0.5])) == (1, False)
    assert select_action(values, True, 1.0, Draws()) == (1, False)  # frozen: no draw at all


@pytest.mark.parametrize(
    "sensed, expected",
    [
        (Sensed([0], [], False, False), [0.005, 0.0, 0.0]),  # TT: tracking a target
        (Sensed([], [1], False, False), [0.0, -0.01, 0.0]),  # NR: a robot near
        (Sensed([0], [1], True, False), [0.005, -0.01, -0.1]),  # WT: in conflict, with both others
        (Sensed([], [], False, False), [0.0, 0.0, 0.0]),
    ],
)
def test_each_reward_term_accumulates_per_step_in_its_own_place(sensed, expected):
    p = params()
    agent = learner(p)
    agent.accumulate_rewards(0, 5, sensed)
    agent.accumulate_rewards(0, 6, sensed)
    assert agent.acc[0] == pytest.approx([2 * v for v in expected])  # [TT, NR, WT]


def test_a_robot_decides_at_a_state_change_and_every_reselect_steps_in_the_same_state():
    p = params()._replace(reselect_steps=3, explore=0.0)
    agent = learner(p, n_robots=1)
    agent.rng = Draws(uniform=[0.5] * 30)
    empty = Sensed([], [], False, False)
    for t, state in enumerate([0, 0, 0, 0, 5, 5, 5, 5]):
        agent.weight(0, t, state, empty)
    assert [int(row[0]) for row in agent.decisions] == [0, 3, 4, 7]  # start, timeout, change, timeout


# --- metrics -----------------------------------------------------------------------------------------------


def test_every_metric_on_hand_built_masks():
    # 4 steps, 2 robots, 2 targets; bit j: robot observes target j
    masks = np.array([[0b01, 0b01],  # both on target 0: tracked 1, waste, busy 2
                      [0b01, 0b10],  # one each: tracked 2, busy 2
                      [0b00, 0b00],  # nothing
                      [0b11, 0b00]], dtype=np.uint32)  # fmt: skip  # robot 0 on both: tracked 2, busy 1
    m = episode_metrics(masks[:, :, None], 2)
    assert m["track_pct"] == pytest.approx(100 * (1 / 2 + 2 / 2 + 0 + 2 / 2) / 4)  # share of targets observed
    assert m["waste_pct"] == pytest.approx(25.0)  # a step with a target observed by two or more
    assert m["tracked_targets"] == pytest.approx((1 + 2 + 0 + 2) / 4)
    assert m["busy_robots"] == pytest.approx((2 + 2 + 0 + 1) / 4)


def test_pure_potential_field_keeps_weight_one_and_the_state_is_capped_counts():
    from museum.model.reference import PotentialField, state_of
    from museum.model.states import state_index

    assert PotentialField().weight(0, 7, 3, Sensed([0], [1], True, True)) == 1.0
    p = params()._replace(max_targets_state=3, max_robots_state=3)
    assert state_of(Sensed([0, 1], [2], False, False), p) == 2 * (3 + 1) + 1  # targets * (cap_r + 1) + robots
    assert state_of(Sensed([0, 1, 2, 3, 4], [1, 2, 3, 4], False, False), p) == state_index(3, 3, 3, 3) == 15


def test_the_initial_scene_places_every_body_inside_the_walls_and_none_overlapping():
    from museum.config import compose
    from museum.model.episode import episode_streams, initial_scene

    cfg = compose(["scenario=extended", "scenario.n_robots=12"])
    for k in range(5):
        scene = initial_scene(cfg, episode_streams(cfg.seed, k))
        xy = np.concatenate([scene.target_xy, scene.robot_xy])
        r = cfg.scenario.body_diameter / 2
        assert (xy >= r).all() and (xy <= cfg.scenario.arena - r).all()
        gaps = np.linalg.norm(xy[:, None] - xy[None], axis=2)[np.triu_indices(len(xy), 1)]
        assert gaps.min() >= cfg.scenario.body_diameter


def test_every_test_the_spec_names_exists():
    import re
    from pathlib import Path

    spec = (Path(__file__).parents[2] / "docs" / "spec.md").read_text()
    table = spec.split("## Rules and the tests that pin them")[1].split("\n## ")[0]
    named = 0
    for line in table.splitlines()[4:]:
        current = None
        for path, name in re.findall(r"`(tests/[\w/]+\.py)?::(\w+)`", line):
            current = path or current
            source = (Path(__file__).parents[2] / current).read_text()
            assert f"def {name}(" in source, f"{current}::{name}"
            named += 1
    assert named >= 30
