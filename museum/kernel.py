"""The compiled episode loop: the whole model of docs/spec.md in one numba function.

Its readable twin is ``museum.reference``; ``tests/test_kernel.py`` holds the two equal on the same seed.
The loop dispatches on the mode to small compiled functions, one per behaviour term or controller,
each reading like its counterpart in the reference. Nothing here allocates inside the step loop.

Units: metres, seconds, radians. Shapes: ``n_r`` robots, ``n_t`` targets, ``n_a`` actions,
``n_s = (cap_t + 1) * (cap_r + 1)`` learning states, state index ``min(targets, cap_t) * (cap_r + 1) +
min(robots, cap_r)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from museum import states
from museum.config import MODES
from museum.metrics import SUM_BUSY, SUM_TRACK_FRACTION, SUM_TRACKED, SUM_WASTE_STEPS

MODE_CODES = {name: code for code, name in enumerate(MODES)}
APF, ALL, SELECTIVE, LEARN = (MODE_CODES[m] for m in ("apf", "all", "selective", "learn"))
# the state formula's one home is museum.states; the loop compiles those very functions
state_index = njit(cache=True, inline="always")(states.state_index)
state_counts = njit(cache=True, inline="always")(states.state_counts)
FREEZE_MEAN, FREEZE_UPDATED, FREEZE_SECOND = 0, 1, 2

# Columns of the decision record (one row per learning decision); the Q row of the new state follows.
DECISION_FIELDS = (
    "step",
    "robot",
    "prev_state",
    "state",
    "action",
    "weight",
    "explored",
    "frozen",
    "froze_prev",
    "updated_q",
    "reward_tt",
    "reward_nr",
    "reward_sc",
    "reward_wt",
    "reward",
)
N_DECISION_FIELDS = len(DECISION_FIELDS)
DECISION_COLUMN = {name: k for k, name in enumerate(DECISION_FIELDS)}
"""column of each decision field (``decisions[:, DECISION_COLUMN["reward"]]``)"""
# the same columns as constants the compiled loop can use (tests/test_kernel.py holds them to the names)
(D_STEP, D_ROBOT, D_PREV_STATE, D_STATE, D_ACTION, D_WEIGHT, D_EXPLORED, D_FROZEN, D_FROZE_PREV, D_UPDATED_Q,
 D_REWARD_TT, D_REWARD_NR, D_REWARD_SC, D_REWARD_WT, D_REWARD) = range(N_DECISION_FIELDS)  # fmt: skip


class KernelParams(NamedTuple):
    """Every scalar of the model, flattened from the config (see ``museum.episode.kernel_params``)."""

    arena: float
    radius: float
    sense_r: float
    robot_r: float
    dt: float
    target_speed: float
    target_noise: float
    wander_noise: float
    wander_gain: float
    full_speed_force: float
    repel_below: float
    full_at: float
    robot_gain: float
    wall_range: float
    wall_gain: float
    mode: int
    ratio: float
    decay_event: bool
    floor: float
    recovery_reset: bool
    coordination: bool
    alpha: float
    gamma: float
    reselect: int
    explore: float
    freeze_margin: float
    freeze_rule: int
    freeze_min_updates: int
    freeze_tolerance: float
    gamma_steps: int
    r_tt: float
    r_nr: float
    r_sc_t: float
    r_sc_r: float
    r_wt: float
    cap_t: int
    cap_r: int


class Carry(NamedTuple):
    """The loop's per-robot memory from one step to the next, so an episode can run in chunks of steps
    (``run_kernel(..., t_start, t_end, ...)``) and return to Python in between -- where signals are
    handled -- with exactly the result of one call over every step."""

    was_conflict: np.ndarray  # (n_r,) bool: in conflict in the previous step (event decay)
    cur_state: np.ndarray  # (n_r,) int64 learning state of the current decision
    cur_action: np.ndarray  # (n_r,) int64 action of the current decision
    last_decision: np.ndarray  # (n_r,) int64 step of the current decision
    acc_tt: np.ndarray  # (n_r,) reward terms accumulated since the current decision
    acc_nr: np.ndarray
    acc_wt: np.ndarray


def new_carry(n_robots: int) -> Carry:
    """The loop's memory before step 0."""
    return Carry(
        was_conflict=np.zeros(n_robots, dtype=np.bool_),
        cur_state=np.zeros(n_robots, dtype=np.int64),
        cur_action=np.zeros(n_robots, dtype=np.int64),
        last_decision=np.zeros(n_robots, dtype=np.int64),
        acc_tt=np.zeros(n_robots),
        acc_nr=np.zeros(n_robots),
        acc_wt=np.zeros(n_robots),
    )


@njit(cache=True, inline="always")
def attraction_profile(d: float, contact: float, repel_below: float, full_at: float) -> float:
    """Signed magnitude of a target's pull at distance d: -1..0 below repel_below, 0..1 up to full_at."""
    if d < repel_below:
        if repel_below <= contact:
            return -1.0
        return max(-1.0, (d - repel_below) / (repel_below - contact))
    if d < full_at:
        return (d - repel_below) / (full_at - repel_below)
    return 1.0


@njit(cache=True, inline="always")
def repulsion_profile(d: float, contact: float, sense_r: float, gain: float) -> float:
    """Magnitude of a detected robot's push: gain at contact, falling linearly to 0 at sense_r."""
    return gain * min(1.0, (sense_r - d) / (sense_r - contact))


@njit(cache=True, inline="always")
def adjust_weight(w: float, conflict: bool, was_conflict: bool, p: KernelParams) -> float:
    """One step of the all-/selective-adjust heuristic for one robot."""
    if conflict:
        if not p.decay_event or not was_conflict:
            return max(w * p.ratio, p.floor)
        return w
    if p.recovery_reset:
        return 1.0
    return w


@njit(cache=True, inline="always")
def should_freeze(q: np.ndarray, updates: np.ndarray, updated: int, change: float, p: KernelParams) -> bool:
    """The coordination rule: the best value exceeds the mean (or, rule 'second', the second best)
    by freeze_margin of its magnitude, once every action has been updated freeze_min_updates times and,
    with freeze_tolerance > 0, only if this update (of action ``updated``) moved its value by at most
    that much (the value has settled)."""
    if p.freeze_tolerance > 0.0 and abs(change) > p.freeze_tolerance:
        return False
    best = 0
    for a in range(q.shape[0]):
        if q[a] > q[best]:
            best = a
        if updates[a] < p.freeze_min_updates:
            return False
    if p.freeze_rule == FREEZE_UPDATED and updated != best:
        return False
    if p.freeze_rule == FREEZE_SECOND:
        second = -np.inf
        for a in range(q.shape[0]):
            if a != best and q[a] > second:
                second = q[a]
        return q[best] - second > p.freeze_margin * abs(second)
    mean = 0.0
    for a in range(q.shape[0]):
        mean += q[a]
    mean /= q.shape[0]
    return q[best] - mean > p.freeze_margin * abs(mean)


@njit(cache=True, inline="always")
def select_action(q: np.ndarray, frozen: bool, explore: float, rng) -> tuple[int, bool]:
    """argmax of Q plus uniform noise (never stored); greedy in a frozen state. Returns (action, explored)."""
    greedy = 0
    for a in range(q.shape[0]):
        if q[a] > q[greedy]:
            greedy = a
    if frozen:
        return greedy, False
    chosen = 0
    best = -np.inf
    for a in range(q.shape[0]):
        v = q[a] + rng.uniform(-explore, explore)
        if v > best:
            best = v
            chosen = a
    return chosen, chosen != greedy


@njit(cache=True)
def run_kernel(
    p: KernelParams,
    t_start: int,
    t_end: int,
    carry: Carry,
    n_dec: int,
    speed: np.ndarray,  # (n_r,) m/s
    action_weights: np.ndarray,  # (n_a,)
    robot_xy: np.ndarray,  # (n_r, 2) in/out
    target_xy: np.ndarray,  # (n_t, 2) in/out
    target_heading: np.ndarray,  # (n_t,) in/out
    wander_heading: np.ndarray,  # (n_r,) in/out
    rng_targets,
    rng_wander,
    rng_explore,
    weights: np.ndarray,  # (n_r,) out: weight used in the last step
    q: np.ndarray,  # (n_r, n_s, n_a) in/out
    frozen: np.ndarray,  # (n_r, n_s) bool in/out
    freeze_step: np.ndarray,  # (n_r, n_s) int64 out, -1 = never
    visits: np.ndarray,  # (n_r, n_s) int64 out: decisions taken in each state
    updates: np.ndarray,  # (n_r, n_s, n_a) int64 out: Q updates of each state-action
    sums: np.ndarray,  # (4,) out: track fraction, waste steps, tracked targets, busy robots (summed)
    rec_robot_xy: np.ndarray,  # (steps or 0, n_r, 2) float32
    rec_target_xy: np.ndarray,  # (steps or 0, n_t, 2) float32
    rec_observed: np.ndarray,  # (steps or 0, n_r) uint32 bit j = robot observes target j
    rec_weight: np.ndarray,  # (steps or 0, n_r) float32
    rec_state: np.ndarray,  # (steps or 0, n_r) uint8
    rec_decisions: np.ndarray,  # (capacity or 0, N_DECISION_FIELDS + n_a) float64
) -> int:
    """Run steps ``t_start`` to ``t_end - 1`` (record arrays are indexed by step); ``n_dec`` decision rows
    are already written. Returns the number of decision rows written so far (0 unless learning and
    recording)."""
    n_r = robot_xy.shape[0]
    n_t = target_xy.shape[0]
    n_a = action_weights.shape[0]
    record = rec_robot_xy.shape[0] > 0
    record_decisions = rec_decisions.shape[0] > 0
    contact = 2.0 * p.radius
    sense_r = p.sense_r
    robot_r = p.robot_r
    lo = p.radius
    hi = p.arena - p.radius

    d_rt = np.empty((n_r, n_t))
    d_rr = np.empty((n_r, n_r))
    n_seen_t = np.zeros(n_r, dtype=np.int64)
    n_seen_r = np.zeros(n_r, dtype=np.int64)
    conflict = np.zeros(n_r, dtype=np.bool_)
    conflict_far = np.zeros(n_r, dtype=np.bool_)
    was_conflict = carry.was_conflict
    observers = np.zeros(n_t, dtype=np.int64)
    vel = np.empty((n_r, 2))
    # learning bookkeeping, one entry per robot
    cur_state = carry.cur_state
    cur_action = carry.cur_action
    last_decision = carry.last_decision
    acc_tt = carry.acc_tt
    acc_nr = carry.acc_nr
    acc_wt = carry.acc_wt
    if p.mode != LEARN and t_start == 0:
        for i in range(n_r):
            weights[i] = 1.0

    for t in range(t_start, t_end):
        # --- sensing: every distance once, from positions at the start of the step
        for i in range(n_r):
            for j in range(n_t):
                dx = target_xy[j, 0] - robot_xy[i, 0]
                dy = target_xy[j, 1] - robot_xy[i, 1]
                d_rt[i, j] = math.sqrt(dx * dx + dy * dy)
            d_rr[i, i] = np.inf
            for m in range(i + 1, n_r):
                dx = robot_xy[m, 0] - robot_xy[i, 0]
                dy = robot_xy[m, 1] - robot_xy[i, 1]
                d = math.sqrt(dx * dx + dy * dy)
                d_rr[i, m] = d
                d_rr[m, i] = d
        for j in range(n_t):
            observers[j] = 0
        busy = 0
        for i in range(n_r):
            nt = 0
            mask = 0
            for j in range(n_t):
                if d_rt[i, j] < sense_r:
                    nt += 1
                    observers[j] += 1
                    mask |= 1 << j
            nr = 0
            for m in range(n_r):
                if d_rr[i, m] < robot_r:
                    nr += 1
            n_seen_t[i] = nt
            n_seen_r[i] = nr
            if nt > 0:
                busy += 1
            if record:
                rec_observed[t, i] = mask
            # conflict: a detected robot is within the sensing radius of a target this robot tracks
            c = False
            far = False
            for j in range(n_t):
                if d_rt[i, j] < sense_r:
                    for m in range(n_r):
                        if d_rr[i, m] < robot_r and d_rt[m, j] < sense_r:
                            c = True
                            if d_rt[i, j] > d_rt[m, j]:
                                far = True
            conflict[i] = c
            conflict_far[i] = far
        # --- metrics of this step
        seen = 0
        waste = False
        for j in range(n_t):
            if observers[j] > 0:
                seen += 1
            if observers[j] > 1:
                waste = True
        sums[SUM_TRACK_FRACTION] += seen / n_t
        sums[SUM_WASTE_STEPS] += 1.0 if waste else 0.0
        sums[SUM_TRACKED] += seen
        sums[SUM_BUSY] += busy

        # --- controllers: each robot's attraction weight for this step
        for i in range(n_r):
            state = state_index(n_seen_t[i], n_seen_r[i], p.cap_t, p.cap_r)
            if p.mode == ALL:
                weights[i] = adjust_weight(weights[i], conflict[i], was_conflict[i], p)
                was_conflict[i] = conflict[i]
            elif p.mode == SELECTIVE:
                weights[i] = adjust_weight(weights[i], conflict_far[i], was_conflict[i], p)
                was_conflict[i] = conflict_far[i]
            elif p.mode == LEARN:
                decide = t == 0
                if t > 0:
                    if n_seen_t[i] > 0:
                        acc_tt[i] += p.r_tt
                    if n_seen_r[i] > 0:
                        acc_nr[i] += p.r_nr
                    if conflict[i]:
                        acc_wt[i] += p.r_wt
                    decide = state != cur_state[i] or t - last_decision[i] >= p.reselect
                if decide:
                    s0 = cur_state[i]
                    a0 = cur_action[i]
                    sc = 0.0
                    reward = 0.0
                    updated_q = np.nan
                    froze_prev = False
                    if t > 0:
                        a_prev, b_prev = state_counts(s0, p.cap_r)
                        m_now, n_now = state_counts(state, p.cap_r)
                        sc = (m_now - a_prev) * p.r_sc_t - (n_now - b_prev) * p.r_sc_r
                        reward = acc_tt[i] + acc_nr[i] + acc_wt[i] + sc
                        if not frozen[i, s0]:
                            best_next = q[i, state, 0]
                            for a in range(1, n_a):
                                best_next = max(best_next, q[i, state, a])
                            discount = p.gamma
                            if p.gamma_steps > 0:  # semi-MDP: discount by the interval's length
                                discount = p.gamma ** ((t - last_decision[i]) / p.gamma_steps)
                            change = p.alpha * (reward + discount * best_next - q[i, s0, a0])
                            q[i, s0, a0] += change
                            updates[i, s0, a0] += 1
                            updated_q = q[i, s0, a0]
                            if p.coordination and should_freeze(q[i, s0], updates[i, s0], a0, change, p):
                                frozen[i, s0] = True
                                freeze_step[i, s0] = t
                                froze_prev = True
                    action, explored = select_action(q[i, state], frozen[i, state], p.explore, rng_explore)
                    visits[i, state] += 1
                    if record_decisions and n_dec < rec_decisions.shape[0]:
                        row = rec_decisions[n_dec]
                        row[D_STEP] = t
                        row[D_ROBOT] = i
                        row[D_PREV_STATE] = s0 if t > 0 else -1
                        row[D_STATE] = state
                        row[D_ACTION] = action
                        row[D_WEIGHT] = action_weights[action]
                        row[D_EXPLORED] = 1.0 if explored else 0.0
                        row[D_FROZEN] = 1.0 if frozen[i, state] else 0.0
                        row[D_FROZE_PREV] = 1.0 if froze_prev else 0.0
                        row[D_UPDATED_Q] = updated_q
                        row[D_REWARD_TT] = acc_tt[i]
                        row[D_REWARD_NR] = acc_nr[i]
                        row[D_REWARD_SC] = sc
                        row[D_REWARD_WT] = acc_wt[i]
                        row[D_REWARD] = reward
                        for a in range(n_a):
                            row[N_DECISION_FIELDS + a] = q[i, state, a]
                        n_dec += 1
                    cur_state[i] = state
                    cur_action[i] = action
                    last_decision[i] = t
                    acc_tt[i] = 0.0
                    acc_nr[i] = 0.0
                    acc_wt[i] = 0.0
                weights[i] = action_weights[cur_action[i]]
            if record:
                rec_weight[t, i] = weights[i]
                rec_state[t, i] = state
                rec_robot_xy[t, i, 0] = robot_xy[i, 0]
                rec_robot_xy[t, i, 1] = robot_xy[i, 1]

        # --- behaviour network: force -> velocity, from the positions at the start of the step
        for i in range(n_r):
            fx = 0.0
            fy = 0.0
            for j in range(n_t):
                d = d_rt[i, j]
                if d < sense_r and d > 0.0:
                    g = weights[i] * attraction_profile(d, contact, p.repel_below, p.full_at) / d
                    fx += g * (target_xy[j, 0] - robot_xy[i, 0])
                    fy += g * (target_xy[j, 1] - robot_xy[i, 1])
            for m in range(n_r):
                d = d_rr[i, m]
                if d < robot_r and d > 0.0:
                    g = repulsion_profile(d, contact, robot_r, p.robot_gain) / d
                    fx += g * (robot_xy[i, 0] - robot_xy[m, 0])
                    fy += g * (robot_xy[i, 1] - robot_xy[m, 1])
            x = robot_xy[i, 0]
            y = robot_xy[i, 1]
            if x < p.wall_range:
                fx += p.wall_gain * (p.wall_range - x) / p.wall_range
            if p.arena - x < p.wall_range:
                fx -= p.wall_gain * (p.wall_range - (p.arena - x)) / p.wall_range
            if y < p.wall_range:
                fy += p.wall_gain * (p.wall_range - y) / p.wall_range
            if p.arena - y < p.wall_range:
                fy -= p.wall_gain * (p.wall_range - (p.arena - y)) / p.wall_range
            if n_seen_t[i] == 0:
                fx += p.wander_gain * math.cos(wander_heading[i])
                fy += p.wander_gain * math.sin(wander_heading[i])
            norm = math.sqrt(fx * fx + fy * fy)
            # full speed along F once |F| >= full_speed_force, proportionally slower below it
            scale = speed[i] / max(norm, p.full_speed_force) if norm > 1e-12 else 0.0
            vel[i, 0] = scale * fx
            vel[i, 1] = scale * fy

        # --- integrate robots; a robot stopped by a wall turns its wander heading away from it
        for i in range(n_r):
            x = robot_xy[i, 0] + vel[i, 0] * p.dt
            y = robot_xy[i, 1] + vel[i, 1] * p.dt
            h = wander_heading[i] + p.wander_noise * rng_wander.standard_normal()
            if x < lo or x > hi:
                x = min(max(x, lo), hi)
                h = math.pi - h
            if y < lo or y > hi:
                y = min(max(y, lo), hi)
                h = -h
            robot_xy[i, 0] = x
            robot_xy[i, 1] = y
            wander_heading[i] = h

        # --- targets: random walk of the heading at constant speed, reflecting off the walls
        for j in range(n_t):
            if record:
                rec_target_xy[t, j, 0] = target_xy[j, 0]
                rec_target_xy[t, j, 1] = target_xy[j, 1]
            h = target_heading[j] + p.target_noise * rng_targets.standard_normal()
            x = target_xy[j, 0] + p.target_speed * p.dt * math.cos(h)
            y = target_xy[j, 1] + p.target_speed * p.dt * math.sin(h)
            if x < lo:
                x = 2.0 * lo - x
                h = math.pi - h
            elif x > hi:
                x = 2.0 * hi - x
                h = math.pi - h
            if y < lo:
                y = 2.0 * lo - y
                h = -h
            elif y > hi:
                y = 2.0 * hi - y
                h = -h
            target_xy[j, 0] = x
            target_xy[j, 1] = y
            target_heading[j] = h
    return n_dec
