"""The readable reference of one step of the model, in plain Python: docs/spec.md as it reads.

``museum.kernel.run_kernel`` is the fast twin; ``tests/test_kernel.py`` runs both from the same scene and
random streams and holds them equal. Keep the order of floating-point operations the same in both.

The controllers share one contract: ``weight(robot, sensed) -> float`` is called once per robot per step
with what that robot senses, and returns the attraction weight it moves with in this step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from museum.kernel import N_DECISION_FIELDS, KernelParams
from museum.states import state_counts, state_index


@dataclass
class Sensed:
    """What one robot senses in one step (local sensing only)."""

    targets: list[int]  # indices of detected targets
    robots: list[int]  # indices of detected robots
    conflict: bool  # a detected robot observes a target this robot observes
    conflict_far: bool  # ... and this robot is the farther of the two from that target


class Controller:
    """Sets each robot's attraction weight from what it senses."""

    def weight(self, robot: int, sensed: Sensed, state: int, step: int) -> float:
        raise NotImplementedError


class PotentialField(Controller):
    """apf: weight 1 always."""

    def weight(self, robot: int, sensed: Sensed, state: int, step: int) -> float:
        return 1.0


class AdjustWeight(Controller):
    """all-adjust (every robot in conflict) or selective-adjust (only the farther robot) heuristic."""

    def __init__(self, p: KernelParams, n_robots: int, selective: bool):
        self.p = p
        self.selective = selective
        self.w = [1.0] * n_robots
        self.was_conflict = [False] * n_robots

    def weight(self, robot: int, sensed: Sensed, state: int, step: int) -> float:
        p = self.p
        conflict = sensed.conflict_far if self.selective else sensed.conflict
        if conflict:
            if not p.decay_event or not self.was_conflict[robot]:
                self.w[robot] = max(self.w[robot] * p.ratio, p.floor)
        elif p.recovery_reset:
            self.w[robot] = 1.0
        self.was_conflict[robot] = conflict
        return self.w[robot]


class Learner(Controller):
    """The learning controller: Q-learning over (targets, robots) states choosing the weight."""

    def __init__(self, p: KernelParams, action_weights, q: np.ndarray, frozen, freeze_step, rng):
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

    def weight(self, robot: int, sensed: Sensed, state: int, step: int) -> float:
        p = self.p
        acc = self.acc[robot]
        if step > 0:
            if sensed.targets:
                acc[0] += p.r_tt
            if sensed.robots:
                acc[1] += p.r_nr
            if sensed.conflict:
                acc[2] += p.r_wt
        if step == 0 or state != self.state[robot] or step - self.last_decision[robot] >= p.reselect:
            self.decide(robot, state, step)
        return self.action_weights[self.action[robot]]

    def decide(self, robot: int, state: int, step: int) -> None:
        p, q = self.p, self.q[robot]
        s0, a0 = self.state[robot], self.action[robot]
        acc = self.acc[robot]
        sc = reward = 0.0
        updated_q = math.nan
        froze = False
        if step > 0:
            (m, n), (a, b) = state_counts(state, p.cap_r), state_counts(s0, p.cap_r)
            sc = (m - a) * p.r_sc_t - (n - b) * p.r_sc_r
            reward = acc[0] + acc[1] + acc[2] + sc
            if not self.frozen[robot, s0]:
                discount = p.gamma
                if p.gamma_steps > 0:
                    discount = p.gamma ** ((step - self.last_decision[robot]) / p.gamma_steps)
                change = p.alpha * (reward + discount * max(q[state]) - q[s0, a0])
                q[s0, a0] += change
                self.updates[robot, s0, a0] += 1
                updated_q = q[s0, a0]
                if p.coordination and self.should_freeze(q[s0], self.updates[robot, s0], a0, change):
                    self.frozen[robot, s0] = True
                    self.freeze_step[robot, s0] = step
                    froze = True
        greedy = int(np.argmax(q[state]))
        if self.frozen[robot, state]:
            action, explored = greedy, False
        else:
            noisy = [q[state, a] + self.rng.uniform(-p.explore, p.explore) for a in range(q.shape[1])]
            action = int(np.argmax(noisy))
            explored = action != greedy
        row = [step, robot, s0 if step > 0 else -1, state, action, self.action_weights[action], explored]
        row += [bool(self.frozen[robot, state]), froze, updated_q, acc[0], acc[1], sc, acc[2], reward]
        self.decisions.append([float(v) for v in row] + list(q[state]))
        assert len(self.decisions[-1]) == N_DECISION_FIELDS + q.shape[1]
        self.state[robot], self.action[robot], self.last_decision[robot] = state, action, step
        self.acc[robot] = [0.0, 0.0, 0.0]

    def should_freeze(self, values: np.ndarray, updates: np.ndarray, updated: int, change: float) -> bool:
        """Best value above the mean (rule 'second': above the second best) by freeze_margin of its
        magnitude, once every action has been updated freeze_min_updates times, and (freeze_tolerance > 0)
        only when this update moved the updated value by at most freeze_tolerance."""
        if self.p.freeze_tolerance > 0 and abs(change) > self.p.freeze_tolerance:
            return False
        if min(updates) < self.p.freeze_min_updates:
            return False
        best = int(np.argmax(values))
        if self.p.freeze_rule == 1 and updated != best:
            return False
        if self.p.freeze_rule == 2:
            second = max(v for a, v in enumerate(values) if a != best)
            return values[best] - second > self.p.freeze_margin * abs(second)
        mean = sum(values) / len(values)
        return values[best] - mean > self.p.freeze_margin * abs(mean)


def attraction(d: float, p: KernelParams) -> float:
    """Target attraction profile: repels closer than repel_below, rises to 1 by full_at, then 1."""
    contact = 2 * p.radius
    if d < p.repel_below:
        return (
            -1.0 if p.repel_below <= contact else max(-1.0, (d - p.repel_below) / (p.repel_below - contact))
        )
    if d < p.full_at:
        return (d - p.repel_below) / (p.full_at - p.repel_below)
    return 1.0


def repulsion(d: float, p: KernelParams) -> float:
    """Robot repulsion: gain at contact, falling linearly to 0 at the robot sensing radius."""
    return p.robot_gain * min(1.0, (p.robot_r - d) / (p.robot_r - 2 * p.radius))


class World:
    """Bodies and their motion; ``step`` advances the whole world by dt."""

    def __init__(self, p: KernelParams, speed, robot_xy, target_xy, target_heading, wander_heading):
        self.p = p
        self.speed = [float(v) for v in speed]
        self.robots = [list(map(float, xy)) for xy in robot_xy]
        self.targets = [list(map(float, xy)) for xy in target_xy]
        self.target_heading = [float(h) for h in target_heading]
        self.wander_heading = [float(h) for h in wander_heading]

    def sense(self) -> list[Sensed]:
        p, R, T = self.p, self.robots, self.targets
        d_rt = [[math.sqrt((t[0] - r[0]) ** 2 + (t[1] - r[1]) ** 2) for t in T] for r in R]
        d_rr = [
            [math.sqrt((o[0] - r[0]) ** 2 + (o[1] - r[1]) ** 2) if o is not r else math.inf for o in R]
            for r in R
        ]
        self.d_rt, self.d_rr = d_rt, d_rr
        out = []
        for i in range(len(R)):
            seen_t = [j for j in range(len(T)) if d_rt[i][j] < p.sense_r]
            seen_r = [m for m in range(len(R)) if d_rr[i][m] < p.robot_r]
            shared = [(j, m) for j in seen_t for m in seen_r if d_rt[m][j] < p.sense_r]
            far = any(d_rt[i][j] > d_rt[m][j] for j, m in shared)
            out.append(Sensed(seen_t, seen_r, bool(shared), far))
        return out

    def force(self, i: int, sensed: Sensed, w: float) -> tuple[float, float]:
        p, r = self.p, self.robots[i]
        fx = fy = 0.0
        for j in sensed.targets:
            d = self.d_rt[i][j]
            if d > 0.0:
                g = w * attraction(d, p) / d
                fx += g * (self.targets[j][0] - r[0])
                fy += g * (self.targets[j][1] - r[1])
        for m in sensed.robots:
            d = self.d_rr[i][m]
            if d > 0.0:
                g = repulsion(d, p) / d
                fx += g * (r[0] - self.robots[m][0])
                fy += g * (r[1] - self.robots[m][1])
        x, y, L, wr = r[0], r[1], p.arena, p.wall_range
        if x < wr:
            fx += p.wall_gain * (wr - x) / wr
        if L - x < wr:
            fx -= p.wall_gain * (wr - (L - x)) / wr
        if y < wr:
            fy += p.wall_gain * (wr - y) / wr
        if L - y < wr:
            fy -= p.wall_gain * (wr - (L - y)) / wr
        if not sensed.targets:
            fx += p.wander_gain * math.cos(self.wander_heading[i])
            fy += p.wander_gain * math.sin(self.wander_heading[i])
        return fx, fy

    def velocity(self, i: int, fx: float, fy: float) -> tuple[float, float]:
        """v = v_max * s_i * F / max(|F|, full_speed_force): full speed along F unless F is weak."""
        norm = math.sqrt(fx * fx + fy * fy)
        scale = self.speed[i] / max(norm, self.p.full_speed_force) if norm > 1e-12 else 0.0
        return scale * fx, scale * fy

    def move(self, velocities, rng_wander, rng_targets) -> None:
        p = self.p
        lo, hi = p.radius, p.arena - p.radius
        for i, (vx, vy) in enumerate(velocities):
            x = self.robots[i][0] + vx * p.dt
            y = self.robots[i][1] + vy * p.dt
            h = self.wander_heading[i] + p.wander_noise * rng_wander.standard_normal()
            if x < lo or x > hi:
                x, h = min(max(x, lo), hi), math.pi - h
            if y < lo or y > hi:
                y, h = min(max(y, lo), hi), -h
            self.robots[i] = [x, y]
            self.wander_heading[i] = h
        for j, (x, y) in enumerate(self.targets):
            h = self.target_heading[j] + p.target_noise * rng_targets.standard_normal()
            x = x + p.target_speed * p.dt * math.cos(h)
            y = y + p.target_speed * p.dt * math.sin(h)
            if x < lo:
                x, h = 2.0 * lo - x, math.pi - h
            elif x > hi:
                x, h = 2.0 * hi - x, math.pi - h
            if y < lo:
                y, h = 2.0 * lo - y, -h
            elif y > hi:
                y, h = 2.0 * hi - y, -h
            self.targets[j] = [x, y]
            self.target_heading[j] = h


def state_of(sensed: Sensed, p: KernelParams) -> int:
    """Learning state index of (min(targets, cap_t), min(robots, cap_r))."""
    return state_index(len(sensed.targets), len(sensed.robots), p.cap_t, p.cap_r)


def run_reference(p: KernelParams, steps: int, world: World, controller: Controller, rng_wander, rng_targets):
    """Run ``steps`` steps; returns per-step robot positions, observation masks and weights."""
    xy, observed, weights = [], [], []
    for t in range(steps):
        sensed = world.sense()
        xy.append([list(r) for r in world.robots])
        observed.append([sum(1 << j for j in s.targets) for s in sensed])
        w = [controller.weight(i, s, state_of(s, p), t) for i, s in enumerate(sensed)]
        weights.append(w)
        velocities = [world.velocity(i, *world.force(i, s, w[i])) for i, s in enumerate(sensed)]
        world.move(velocities, rng_wander, rng_targets)
    return np.array(xy), np.array(observed, dtype=np.uint32), np.array(weights)
