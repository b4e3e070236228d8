"""The readable reference of the model, in plain Python: docs/spec.md as it reads.

``museum.model.kernel`` is the fast twin: every function or method here has a compiled counterpart of the same
name, and ``tests/model/test_kernel.py`` holds each pair equal on random inputs, whole episodes exactly over a
short horizon and long episodes statistically. Keep the order of floating-point operations the same in
both.

The controllers share the kernel's contract: ``weight(i, t, state, sensed) -> float`` is called once per
robot per step with what that robot senses, and returns the attraction weight it moves with in this step
(the compiled twin adds the memory and parameters as arguments, since compiled functions hold no state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from museum.config import HEURISTIC_MODES
from museum.model.kernel_data import (
    EVASIVE,
    FREEZE_SECOND,
    FREEZE_UPDATED,
    N_DECISION_FIELDS,
    RANDOM_WALK,
    STRAIGHT,
    WAYPOINTS,
    KernelParams,
)
from museum.model.metrics import MASK_BITS, mask_words
from museum.model.states import n_states, state_counts, state_index


@dataclass
class Sensed:
    """What one robot senses in one step (local sensing only)."""

    targets: list[int]  # indices of detected targets
    robots: list[int]  # indices of detected robots
    conflict: bool  # a detected robot observes a target this robot observes
    conflict_far: bool  # ... and this robot is the farther of the two from that target


# --- controllers ---------------------------------------------------------------------------------------


class Controller:
    """Sets each robot's attraction weight from what it senses."""

    def weight(self, i: int, t: int, state: int, sensed: Sensed) -> float:
        raise NotImplementedError

    def remember_onsets(self, t: int, sensed: list[Sensed]) -> None:
        """First arrival (M3): only the learner remembers when each robot began observing each target."""


class PotentialField(Controller):
    """apf: weight 1 always (kernel: apf_weight)."""

    def weight(self, i: int, t: int, state: int, sensed: Sensed) -> float:
        return 1.0


def adjust_weight(w: float, conflict: bool, was_conflict: bool, p: KernelParams) -> float:
    """One step of the all-/selective-adjust heuristic for one robot."""
    if conflict:
        return max(w * p.ratio, p.floor) if not p.decay_event or not was_conflict else w
    return 1.0 if p.recovery_reset else w


class AdjustWeight(Controller):
    """all-adjust (every robot in conflict) or selective-adjust (only the farther robot) heuristic
    (kernel: all_adjust_weight, selective_adjust_weight)."""

    def __init__(self, p: KernelParams, n_robots: int, selective: bool):
        self.p = p
        self.selective = selective
        self.w = [1.0] * n_robots
        self.was_conflict = [False] * n_robots

    def weight(self, i: int, t: int, state: int, sensed: Sensed) -> float:
        conflict = sensed.conflict_far if self.selective else sensed.conflict
        self.w[i] = adjust_weight(self.w[i], conflict, self.was_conflict[i], self.p)
        self.was_conflict[i] = conflict
        return self.w[i]


def state_change_reward(prev_state: int, state: int, p: KernelParams) -> float:
    """SC: gained targets earn reward_sc_target each, gained robots cost reward_sc_robot each."""
    (m, n), (a, b) = state_counts(state, p.max_robots_state), state_counts(prev_state, p.max_robots_state)
    return (m - a) * p.reward_sc_target - (n - b) * p.reward_sc_robot


def should_freeze(values, updates, updated: int, change: float, p: KernelParams) -> bool:
    """Best value above the mean (rule 'second': above the second best) by freeze_margin of its magnitude,
    once every action has been updated freeze_min_updates times, and (freeze_tolerance > 0) only when this
    update moved the updated value by at most freeze_tolerance."""
    if p.freeze_tolerance > 0 and abs(change) > p.freeze_tolerance:
        return False
    if min(updates) < p.freeze_min_updates:
        return False
    best = int(np.argmax(values))
    if p.freeze_rule == FREEZE_UPDATED and updated != best:
        return False
    if p.freeze_rule == FREEZE_SECOND:
        second = max(v for a, v in enumerate(values) if a != best)
        return values[best] - second > p.freeze_margin * abs(second)
    mean = sum(values) / len(values)
    return values[best] - mean > p.freeze_margin * abs(mean)


def select_action(values, frozen: bool, explore: float, rng) -> tuple[int, bool]:
    """argmax of Q plus uniform noise (never stored); greedy in a frozen state. Returns (action, explored)."""
    greedy = int(np.argmax(values))
    if frozen:
        return greedy, False
    noisy = [values[a] + rng.uniform(-explore, explore) for a in range(len(values))]
    action = int(np.argmax(noisy))
    return action, action != greedy


class Learner(Controller):
    """The learning controller: Q-learning over (targets, robots) states choosing the weight (kernel:
    learn_weight, with accumulate_rewards, decide, q_update, record_decision)."""

    def __init__(
        self, p: KernelParams, action_weights, q: np.ndarray, frozen, freeze_step, rng, n_targets: int = 1,
        speed_factor=None,
    ):  # fmt: skip
        self.p = p
        self.action_weights = list(action_weights)
        self.q, self.frozen, self.freeze_step, self.rng = q, frozen, freeze_step, rng
        self.updates = np.zeros(q.shape, dtype=np.int64)
        n_r = q.shape[0]
        self.state = [0] * n_r
        self.action = [0] * n_r
        self.last_decision = [0] * n_r
        self.acc = [[0.0, 0.0, 0.0] for _ in range(n_r)]  # TT, NR, WT since the last decision
        self.decisions: list[list[float]] = []
        self.onset = [[-1] * n_targets for _ in range(n_r)]  # step i began observing j unbroken; -1: not
        self.speed_factor = [1.0] * n_r if speed_factor is None else [float(s) for s in speed_factor]

    def weight(self, i: int, t: int, state: int, sensed: Sensed) -> float:
        if t > 0:
            self.accumulate_rewards(i, t, sensed)
        if t == 0 or state != self.state[i] or t - self.last_decision[i] >= self.reselect_interval(i):
            self.decide(i, t, state)
        return self.action_weights[self.action[i]]

    def reselect_interval(self, i: int) -> int:
        """N steps; under decision timing (M4) N / s_i^k for robot i's speed factor, rounded, at least 1."""
        p = self.p
        if p.reselect_speed_exponent == 0.0:
            return p.reselect_steps
        return max(1, math.floor(p.reselect_steps / self.speed_factor[i] ** p.reselect_speed_exponent + 0.5))

    def remember_onsets(self, t: int, sensed: list[Sensed]) -> None:
        for i, s in enumerate(sensed):
            for j in range(len(self.onset[i])):
                if j not in s.targets:
                    self.onset[i][j] = -1
                elif self.onset[i][j] < 0:
                    self.onset[i][j] = t

    def earns_tracking(self, i: int, t: int, sensed: Sensed) -> bool:
        """TT for tracking a target; under first arrival (M3) only for a target no other robot has
        observed longer, or one this robot has observed for contest_delay steps."""
        p = self.p
        if not p.credit_first:
            return bool(sensed.targets)
        for j in sensed.targets:
            start = self.onset[i][j]
            if p.contest_delay >= 0 and t - start >= p.contest_delay:
                return True
            if not any(0 <= other[j] < start for other in self.onset):
                return True
        return False

    def accumulate_rewards(self, i: int, t: int, sensed: Sensed) -> None:
        """TT tracking a target, NR near a robot, WT in conflict, per step."""
        acc, p = self.acc[i], self.p
        if self.earns_tracking(i, t, sensed):
            acc[0] += p.reward_track_step
        if sensed.robots:
            acc[1] += p.reward_near_robot_step
        if sensed.conflict:
            acc[2] += p.reward_waste_step

    def q_update(self, i: int, t: int, state: int, reward: float) -> tuple[float, bool]:
        """Update Q of the current decision (unless frozen), then the coordination rule."""
        p, q = self.p, self.q[i]
        s0, a0 = self.state[i], self.action[i]
        if self.frozen[i, s0]:
            return math.nan, False
        # semi-MDP (gamma_steps > 0): discount by the interval's length
        discount = p.gamma ** ((t - self.last_decision[i]) / p.gamma_steps) if p.gamma_steps > 0 else p.gamma
        change = p.alpha * (reward + discount * max(q[state]) - q[s0, a0])
        q[s0, a0] += change
        self.updates[i, s0, a0] += 1
        froze = bool(p.coordination and should_freeze(q[s0], self.updates[i, s0], a0, change, p))
        if froze:
            self.frozen[i, s0], self.freeze_step[i, s0] = True, t
        return q[s0, a0], froze

    def decide(self, i: int, t: int, state: int) -> None:
        """End robot i's current decision (reward, Q update, freeze) and choose the action of the next."""
        acc = self.acc[i]
        sc = reward = 0.0
        updated_q, froze = math.nan, False
        if t > 0:
            sc = state_change_reward(self.state[i], state, self.p)
            reward = acc[0] + acc[1] + acc[2] + sc
            updated_q, froze = self.q_update(i, t, state, reward)
        action, explored = select_action(self.q[i, state], self.frozen[i, state], self.p.explore, self.rng)
        self.record_decision(i, t, state, action, explored, froze, updated_q, sc, reward)
        self.state[i], self.action[i], self.last_decision[i] = state, action, t
        self.acc[i] = [0.0, 0.0, 0.0]

    def record_decision(self, i, t, state, action, explored, froze, updated_q, sc, reward) -> None:
        acc = self.acc[i]
        row = [t, i, self.state[i] if t > 0 else -1, state, action, self.action_weights[action], explored]
        row += [bool(self.frozen[i, state]), froze, updated_q, acc[0], acc[1], sc, acc[2], reward]
        self.decisions.append([float(v) for v in row] + list(self.q[i, state]))
        assert len(self.decisions[-1]) == N_DECISION_FIELDS + self.q.shape[2]


def make_controller(mode: str, p: KernelParams, n_robots: int, learner: dict | None = None) -> Controller:
    """The reference controller of a mode (``learner``: the Learner's tables and stream, for mode learn)."""
    if mode == "apf":
        return PotentialField()
    if mode in HEURISTIC_MODES:
        return AdjustWeight(p, n_robots, selective=mode == "selective")
    if mode == "learn":
        return Learner(p, **(learner or {}))
    raise ValueError(f"no reference controller for mode {mode!r}")


# --- the behaviour network -----------------------------------------------------------------------------


def attraction_profile(d: float, p: KernelParams) -> float:
    """Target attraction profile: repels closer than repel_below, rises to 1 by full_at, then 1."""
    contact = 2 * p.radius
    if d < p.attract_repel_below:
        return (
            -1.0
            if p.attract_repel_below <= contact
            else max(-1.0, (d - p.attract_repel_below) / (p.attract_repel_below - contact))
        )
    if d < p.attract_full_at:
        return (d - p.attract_repel_below) / (p.attract_full_at - p.attract_repel_below)
    return 1.0


def repulsion_profile(d: float, p: KernelParams) -> float:
    """Robot repulsion: gain at contact, falling linearly to 0 at the robot sensing radius."""
    return p.robot_repulsion_gain * min(
        1.0, (p.robot_sense_radius - d) / (p.robot_sense_radius - 2 * p.radius)
    )


def add_walls(fx: float, fy: float, x: float, y: float, p: KernelParams) -> tuple[float, float]:
    """Each wall pushes, rising linearly from 0 at wall_range to wall_gain at the wall."""
    L, wr = p.arena, p.wall_range
    if x < wr:
        fx += p.wall_gain * (wr - x) / wr
    if L - x < wr:
        fx -= p.wall_gain * (wr - (L - x)) / wr
    if y < wr:
        fy += p.wall_gain * (wr - y) / wr
    if L - y < wr:
        fy -= p.wall_gain * (wr - (L - y)) / wr
    return fx, fy


def add_wander(fx: float, fy: float, heading: float, p: KernelParams) -> tuple[float, float]:
    """The wander force along the robot's wander heading (while no target is detected)."""
    return fx + p.wander_gain * math.cos(heading), fy + p.wander_gain * math.sin(heading)


def velocity(fx: float, fy: float, speed: float, p: KernelParams) -> tuple[float, float]:
    """v = v_max * s_i * F / max(|F|, full_speed_force): full speed along F unless F is weak."""
    norm = math.sqrt(fx * fx + fy * fy)
    scale = speed / max(norm, p.full_speed_force) if norm > 1e-12 else 0.0
    return scale * fx, scale * fy


def wrap_angle(a: float) -> float:
    """The angle a in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def clamp(x: float, bound: float) -> float:
    """x limited to [-bound, bound]."""
    return min(max(x, -bound), bound)


def reflect(x: float, y: float, h: float, lo: float, hi: float) -> tuple[float, float, float]:
    """Mirror a point that left [lo, hi]^2 back inside, and its heading with it."""
    if x < lo:
        x, h = 2.0 * lo - x, math.pi - h
    elif x > hi:
        x, h = 2.0 * hi - x, math.pi - h
    if y < lo:
        y, h = 2.0 * lo - y, -h
    elif y > hi:
        y, h = 2.0 * hi - y, -h
    return x, y, h


def distance(a: list[float], b: list[float]) -> float:
    """|b - a| with the kernel's operations: squares as products (``x ** 2`` is libm's pow, which can round
    the last bit differently)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    return math.sqrt(dx * dx + dy * dy)


class World:
    """Bodies and their motion; ``sense``, ``force`` and ``move`` advance the world by one step."""

    def __init__(
        self, p: KernelParams, speed, robot_xy, target_xy, target_heading, wander_heading, exhibits=(),
        target_goal=None,
    ):  # fmt: skip
        self.p = p
        self.speed = [float(v) for v in speed]
        self.robots = [list(map(float, xy)) for xy in robot_xy]
        self.targets = [list(map(float, xy)) for xy in target_xy]
        self.target_heading = [float(h) for h in target_heading]
        self.wander_heading = [float(h) for h in wander_heading]
        self.exhibits = [list(map(float, xy)) for xy in exhibits]
        self.target_goal = (
            [int(g) for g in target_goal] if target_goal is not None else [0] * len(self.targets)
        )
        self.target_dwell = [0] * len(self.targets)
        self.velocities = [[0.0, 0.0] for _ in self.robots]  # each robot's velocity in the last step
        self.body_heading = list(self.wander_heading)  # the unicycle body (M1) starts facing its wander

    # sensing
    def measure_distances(self) -> None:
        R, T = self.robots, self.targets
        self.d_rt = [[distance(r, t) for t in T] for r in R]
        self.d_rr = [[distance(r, o) if o is not r else math.inf for o in R] for r in R]

    def sense_robot(self, i: int) -> Sensed:
        p, d_rt, d_rr = self.p, self.d_rt, self.d_rr
        seen_t = [j for j in range(len(self.targets)) if d_rt[i][j] < p.sense_radius]
        seen_r = [m for m in range(len(self.robots)) if d_rr[i][m] < p.robot_sense_radius]
        shared = [(j, m) for j in seen_t for m in seen_r if d_rt[m][j] < p.sense_radius]
        far = any(d_rt[i][j] > d_rt[m][j] for j, m in shared)
        return Sensed(seen_t, seen_r, bool(shared), far)

    def sense(self) -> list[Sensed]:
        self.measure_distances()
        return [self.sense_robot(i) for i in range(len(self.robots))]

    # the behaviour network
    def add_attraction(self, fx: float, fy: float, i: int, w: float, sensed: Sensed) -> tuple[float, float]:
        r = self.robots[i]
        for j in sensed.targets:
            d = self.d_rt[i][j]
            if d > 0.0:
                g = w * attraction_profile(d, self.p) / d
                fx += g * (self.targets[j][0] - r[0])
                fy += g * (self.targets[j][1] - r[1])
        return fx, fy

    def add_repulsion(self, fx: float, fy: float, i: int, sensed: Sensed) -> tuple[float, float]:
        r = self.robots[i]
        for m in sensed.robots:
            d = self.d_rr[i][m]
            if d > 0.0:
                g = repulsion_profile(d, self.p) / d
                fx += g * (r[0] - self.robots[m][0])
                fy += g * (r[1] - self.robots[m][1])
        return fx, fy

    def force(self, i: int, sensed: Sensed, w: float) -> tuple[float, float]:
        fx, fy = self.add_attraction(0.0, 0.0, i, w, sensed)
        fx, fy = self.add_repulsion(fx, fy, i, sensed)
        fx, fy = add_walls(fx, fy, self.robots[i][0], self.robots[i][1], self.p)
        if not sensed.targets:
            fx, fy = add_wander(fx, fy, self.wander_heading[i], self.p)
        return fx, fy

    def velocity(self, i: int, fx: float, fy: float) -> tuple[float, float]:
        return velocity(fx, fy, self.speed[i], self.p)

    def inertia(self, i: int, vx: float, vy: float) -> tuple[float, float]:
        """Inertia (M1): the unicycle turns towards (vx, vy), drives along its heading at the wanted speed
        times the cosine of the turn still left, and reaches that speed as fast as its motor allows."""
        p, heading = self.p, self.body_heading[i]
        wanted_speed = math.sqrt(vx * vx + vy * vy)
        if wanted_speed > 1e-12:
            goal = math.atan2(vy, vx)
            heading += clamp(
                wrap_angle(goal - heading), p.max_turn_rate * p.dt if p.max_turn_rate > 0 else math.inf
            )
            wanted_speed *= max(0.0, math.cos(goal - heading))
        speed = math.sqrt(sum(c * c for c in self.velocities[i]))
        speed += clamp(wanted_speed - speed, p.max_accel * p.dt if p.max_accel > 0 else math.inf)
        self.body_heading[i] = heading
        return speed * math.cos(heading), speed * math.sin(heading)

    def drive(self, i: int, sensed: Sensed, w: float) -> tuple[float, float]:
        """The behaviour network's velocity, through the body when it has inertia."""
        vx, vy = self.velocity(i, *self.force(i, sensed, w))
        if self.p.max_accel > 0.0 or self.p.max_turn_rate > 0.0:
            vx, vy = self.inertia(i, vx, vy)
        self.velocities[i] = [vx, vy]
        return vx, vy

    # motion
    def move_robot(self, i: int, vx: float, vy: float, rng_wander) -> None:
        """Integrate; a robot stopped by a wall turns its wander heading away from it."""
        p = self.p
        lo, hi = p.radius, p.arena - p.radius
        x = self.robots[i][0] + vx * p.dt
        y = self.robots[i][1] + vy * p.dt
        h = self.wander_heading[i] + p.wander_turn_noise * rng_wander.standard_normal()
        if x < lo or x > hi:
            x, h = min(max(x, lo), hi), math.pi - h
        if y < lo or y > hi:
            y, h = min(max(y, lo), hi), -h
        self.robots[i] = [x, y]
        self.wander_heading[i] = h

    def push_apart(self, i: int, m: int) -> None:
        """Body contact (M2): overlapping robots i and m move apart along the line between them, robot i by
        s_m^k / (s_i^k + s_m^k) of the overlap (the faster motor yields less), m by the rest."""
        p, a, b = self.p, self.robots[i], self.robots[m]
        dx, dy = b[0] - a[0], b[1] - a[1]
        d = math.sqrt(dx * dx + dy * dy)
        overlap = 2.0 * p.radius - d
        if overlap <= 0.0 or d <= 0.0:
            return
        strength_i, strength_m = self.speed[i] ** p.contact_exponent, self.speed[m] ** p.contact_exponent
        share_i = strength_m / (strength_i + strength_m)
        lo, hi = p.radius, p.arena - p.radius
        push_i, push_m = overlap * share_i / d, overlap * (1.0 - share_i) / d
        self.robots[i] = [min(max(a[0] - push_i * dx, lo), hi), min(max(a[1] - push_i * dy, lo), hi)]
        self.robots[m] = [min(max(b[0] + push_m * dx, lo), hi), min(max(b[1] + push_m * dy, lo), hi)]

    def resolve_contacts(self) -> None:
        for i in range(len(self.robots)):
            for m in range(i + 1, len(self.robots)):
                self.push_apart(i, m)

    def advance_target(self, j: int, h: float, speed: float) -> None:
        p = self.p
        x = self.targets[j][0] + speed * p.dt * math.cos(h)
        y = self.targets[j][1] + speed * p.dt * math.sin(h)
        x, y, h = reflect(x, y, h, p.radius, p.arena - p.radius)
        self.targets[j] = [x, y]
        self.target_heading[j] = h

    def random_walk_target(self, j: int, rng) -> None:
        self.advance_target(
            j,
            self.target_heading[j] + self.p.target_heading_noise * rng.standard_normal(),
            self.p.target_speed,
        )

    def straight_target(self, j: int) -> None:
        self.advance_target(j, self.target_heading[j], self.p.target_speed)

    def evasion(self, j: int) -> tuple[float, float]:
        """Sum of repulsions from the robots within evade_radius, each falling from 1 to 0 at the radius."""
        p, t = self.p, self.targets[j]
        fx = fy = 0.0
        for i, r in enumerate(self.robots):
            d = self.d_rt[i][j]
            if d < p.evade_radius and d > 0.0:
                g = (p.evade_radius - d) / p.evade_radius / d
                fx += g * (t[0] - r[0])
                fy += g * (t[1] - r[1])
        return fx, fy

    def evasive_target(self, j: int, rng) -> None:
        noise = self.p.target_heading_noise * rng.standard_normal()  # drawn every step: aligned streams
        fx, fy = self.evasion(j)
        norm = math.sqrt(fx * fx + fy * fy)
        if norm > 1e-12:
            self.advance_target(j, math.atan2(fy, fx), self.p.evade_speed * min(1.0, norm))
        else:
            self.advance_target(j, self.target_heading[j] + noise, self.p.target_speed)

    def waypoint_target(self, j: int, rng) -> None:
        p = self.p
        if self.target_dwell[j] > 0:
            self.target_dwell[j] -= 1
            return
        g = self.target_goal[j]
        ex, ey = self.exhibits[g]
        dx, dy = ex - self.targets[j][0], ey - self.targets[j][1]
        d = math.sqrt(dx * dx + dy * dy)
        reach = p.target_speed * p.dt
        if d > reach:
            self.targets[j] = [self.targets[j][0] + reach * dx / d, self.targets[j][1] + reach * dy / d]
            self.target_heading[j] = math.atan2(dy, dx)
            return
        self.targets[j] = [ex, ey]
        self.target_dwell[j] = int(rng.uniform(0.0, 2.0 * p.dwell_mean) / p.dt)
        n_e = len(self.exhibits)
        self.target_goal[j] = (g + 1 + int(rng.random() * (n_e - 1))) % n_e

    def move_targets(self, rng_targets) -> None:
        motion = self.p.target_motion
        for j in range(len(self.targets)):
            if motion == RANDOM_WALK:
                self.random_walk_target(j, rng_targets)
            elif motion == STRAIGHT:
                self.straight_target(j)
            elif motion == WAYPOINTS:
                self.waypoint_target(j, rng_targets)
            else:
                assert motion == EVASIVE
                self.evasive_target(j, rng_targets)

    def move(self, velocities, rng_wander, rng_targets) -> None:
        for i, (vx, vy) in enumerate(velocities):
            self.move_robot(i, vx, vy, rng_wander)
        if self.p.contact_push:
            self.resolve_contacts()
        self.move_targets(rng_targets)


def observation_mask(targets: list[int], n_words: int) -> list[int]:
    """The words of a robot's observation mask: bit j % 32 of word j // 32 set for each target j it detects."""
    return [sum(1 << (j - MASK_BITS * w) for j in targets if j // MASK_BITS == w) for w in range(n_words)]


def state_of(sensed: Sensed, p: KernelParams) -> int:
    """Learning state index of (min(targets, cap_t), min(robots, cap_r))."""
    return state_index(len(sensed.targets), len(sensed.robots), p.max_targets_state, p.max_robots_state)


def episode_twin(cfg, episode: int):
    """The readable twin of episode ``episode`` of ``cfg`` before step 0, from the same scene and streams as
    ``museum.model.episode.run_episode``: (params, world, controller, streams); run it with ``run_reference``."""
    from museum.config import speed_factors
    from museum.model.episode import action_weights, episode_streams, initial_scene, kernel_params

    streams = episode_streams(cfg.seed, episode)
    scene = initial_scene(cfg, streams)
    p = kernel_params(cfg)
    factors = speed_factors(cfg)
    world = World(p, np.asarray(factors) * cfg.scenario.robot_speed, scene.robot_xy, scene.target_xy,
                  scene.target_heading, scene.wander_heading, scene.exhibits, scene.target_goal)  # fmt: skip
    n_r, n_s = cfg.scenario.n_robots, n_states(p.max_targets_state, p.max_robots_state)
    tables = dict(
        action_weights=action_weights(cfg), q=np.full((n_r, n_s, len(cfg.learn.weights)), cfg.learn.q_init),
        frozen=np.zeros((n_r, n_s), bool), freeze_step=np.full((n_r, n_s), -1), rng=streams.explore,
        n_targets=cfg.scenario.n_targets, speed_factor=factors,
    )  # fmt: skip
    return p, world, make_controller(cfg.mode.name, p, n_r, tables), streams


def run_reference(p: KernelParams, steps: int, world: World, controller: Controller, rng_wander, rng_targets):
    """Run ``steps`` steps; returns per-step robot positions, target positions, observation masks
    ((steps, n_r, words) uint32), weights."""
    xy, txy, observed, weights = [], [], [], []
    n_words = mask_words(len(world.targets))
    for t in range(steps):
        sensed = world.sense()
        if p.credit_first:
            controller.remember_onsets(t, sensed)
        xy.append([list(r) for r in world.robots])
        txy.append([list(r) for r in world.targets])
        observed.append([observation_mask(s.targets, n_words) for s in sensed])
        w = [controller.weight(i, t, state_of(s, p), s) for i, s in enumerate(sensed)]
        weights.append(w)
        velocities = [world.drive(i, s, w[i]) for i, s in enumerate(sensed)]
        world.move(velocities, rng_wander, rng_targets)
    return np.array(xy), np.array(txy), np.array(observed, dtype=np.uint32), np.array(weights)
