"""The compiled model of docs/spec.md: small numba functions, one per behaviour term, and the loop that
calls them.

Each function here has a counterpart of the same name in the readable twin ``museum.model.reference``;
``tests/model/test_kernel.py`` holds each pair equal on random inputs, whole episodes exactly over a short
horizon, and long episodes statistically. Nothing here allocates inside the step loop.

The controller contract (both twins): a controller is one function
``weight(i, t, state, sensing, memory, p) -> float`` -- the attraction weight robot ``i`` moves with in
step ``t``, from what it senses and its own memory. ``controller_weight`` calls the one of the mode
(a dispatch on the mode code rather than a function argument: numba cannot cache a loop that takes a
function as an argument, and would recompile it in every process).

Units: metres, seconds, radians. Shapes: ``n_r`` robots, ``n_t`` targets, ``n_a`` actions, ``n_s``
learning states (``museum.model.states``).
"""

from __future__ import annotations

import math

import numpy as np

from museum.model import states
from museum.model.jit_cache import compiled, entry_point, flush_if_changed
from museum.model.kernel_data import (
    ALL,
    APF,
    BODIES_PER_CELL,
    D_ACTION,
    D_EXPLORED,
    D_FROZE_PREV,
    D_FROZEN,
    D_PREV_STATE,
    D_REWARD,
    D_REWARD_NR,
    D_REWARD_SC,
    D_REWARD_TT,
    D_REWARD_WT,
    D_ROBOT,
    D_STATE,
    D_STEP,
    D_UPDATED_Q,
    D_WEIGHT,
    EVASIVE,
    FREEZE_SECOND,
    FREEZE_UPDATED,
    GRID_MIN_SIDE,
    LEARN,
    N_DECISION_FIELDS,
    NEAR,
    PURSUERS,
    RANDOM_WALK,
    SEEN,
    SELECTIVE,
    STRAIGHT,
    WAYPOINTS,
    KernelParams,
    Memory,
    Record,
    Sensing,
    World,
    grown,
)
from museum.model.metrics import MASK_BITS, SUM_BUSY, SUM_TRACK_FRACTION, SUM_TRACKED, SUM_WASTE_STEPS
from museum.model.pcg64 import next_double, standard_normal, uniform

# the state formula's one home is museum.model.states; the kernel compiles those very functions
state_index = compiled(states.state_index)
state_counts = compiled(states.state_counts)
# the time-based reward terms a robot accumulates between two decisions (Memory.reward_acc columns)
R_TT, R_NR, R_WT = 0, 1, 2

# --- sensing -------------------------------------------------------------------------------------------


@compiled
def grid_side(n_bodies: int, p: KernelParams) -> int:
    """Cells per side of the sensing grid: each cell wider than the largest sensing radius (by a margin far
    above the rounding of ``cell_column``, so two bodies within reach are never two columns apart), and no
    more cells than n_bodies / BODIES_PER_CELL."""
    reach = max(p.sense_radius, p.robot_sense_radius)
    if p.target_motion == EVASIVE:
        reach = max(reach, p.evade_radius)
    side = 1
    while (side + 1) * reach * (1.0 + 1e-9) <= p.arena and (side + 1) ** 2 * BODIES_PER_CELL <= n_bodies:
        side += 1
    return side if side >= GRID_MIN_SIDE else 1


@compiled
def cell_column(x: float, side: int, per_metre: float) -> int:
    """The grid column (or row, for y) of a coordinate, with ``per_metre`` = side / arena (a product, not a
    division per body: its rounding is far inside the cells' margin); outside the arena, the nearest
    border one."""
    return min(max(int(x * per_metre), 0), side - 1)


@compiled
def cell_of(x: float, y: float, side: int, per_metre: float) -> int:
    """The grid cell of a point, row by row."""
    return cell_column(y, side, per_metre) * side + cell_column(x, side, per_metre)


@compiled
def bin_bodies(
    xy: np.ndarray, side: int, per_metre: float, cell: np.ndarray, first: np.ndarray, by_cell: np.ndarray
) -> None:
    """Counting sort of bodies by grid cell: cell c's bodies, ascending, are by_cell[first[c]:first[c + 1]]."""
    n_cells = side * side
    for c in range(n_cells + 1):
        first[c] = 0
    for b in range(xy.shape[0]):
        cell[b] = cell_of(xy[b, 0], xy[b, 1], side, per_metre)
        first[cell[b]] += 1
    end = 0
    for c in range(n_cells):  # first[c] := the end of cell c
        end += first[c]
        first[c] = end
    first[n_cells] = xy.shape[0]
    for b in range(xy.shape[0] - 1, -1, -1):  # filled from each end backwards: first[c] ends at its start
        first[cell[b]] -= 1
        by_cell[first[cell[b]]] = b


@compiled
def reach_squared(r: float) -> float:
    """The smallest squared distance whose square root is not below r: ``d2 < reach_squared(r)`` holds
    exactly when ``sqrt(d2) < r`` (sqrt is correctly rounded and monotonic), so a pair is tested before any
    square root is taken and the test agrees with the all-pairs loop's ``d < r`` bit for bit."""
    x = r * r  # within an ulp or two of the threshold
    while x > 0.0 and math.sqrt(x) >= r:
        x = math.nextafter(x, 0.0)
    while math.sqrt(x) < r:
        x = math.nextafter(x, math.inf)
    return x


@compiled
def list_reach_squared(k: int, r: float, sensing: Sensing) -> float:
    """``reach_squared(r)`` for list k (SEEN, NEAR, PURSUERS), kept in the scratch while the radius stays r:
    it takes a few square roots, too many to spend on every step of a small team."""
    cache = sensing.reach
    if cache[k, 0] != r:
        cache[k, 0] = r
        cache[k, 1] = reach_squared(r)
    return cache[k, 1]


@compiled
def take_roots(out_d: np.ndarray, row: int, n: int) -> None:
    """The first n squared distances of a row (as far as it has room) replaced by their square roots."""
    for k in range(min(n, out_d.shape[1])):
        out_d[row, k] = math.sqrt(out_d[row, k])


@compiled
def add_if(b: int, d: float, keep: bool, out: np.ndarray, out_d: np.ndarray, row: int, n: int) -> int:
    """Body b at distance d (or its square, rooted later) as entry n of a list, written always (if it has
    room) and kept only if ``keep``: no branch on the distance, which would be mispredicted as the bodies
    move. Returns the list's new length."""
    if n < out.shape[1]:
        out[row, n] = b
        out_d[row, n] = d
    return n + (1 if keep else 0)


@compiled
def consider(
    b: int, x: float, y: float, reach2: float, xy: np.ndarray, out: np.ndarray, out_d: np.ndarray,
    row: int, n: int,
) -> int:  # fmt: skip
    """Body b as entry n of a list if within reach of (x, y) (its squared distance below ``reach2``, from
    ``reach_squared``), with its squared distance (the caller takes the roots of those
    kept). Returns the list's new length."""
    dx = xy[b, 0] - x
    dy = xy[b, 1] - y
    d2 = dx * dx + dy * dy
    return add_if(b, d2, d2 < reach2, out, out_d, row, n)


@compiled
def row_run(gy: int, lo_x: int, hi_x: int, side: int, first: np.ndarray) -> tuple[int, int]:
    """The run of by_cell that holds row gy's cells lo_x to hi_x; an empty one outside the grid."""
    if gy < 0 or gy >= side:
        return 0, 0
    return first[gy * side + lo_x], first[gy * side + hi_x + 1]


@compiled
def gather(
    x: float, y: float, cx: int, cy: int, reach2: float, xy: np.ndarray, side: int,
    first: np.ndarray, by_cell: np.ndarray, out: np.ndarray, out_d: np.ndarray, row: int,
) -> int:  # fmt: skip
    """The bodies of ``xy`` within reach of (x, y) (squared distance below ``reach2``),
    from the 3 x 3 cells around its own (column cx, row cy), into row ``row`` of out (index, ascending) and
    out_d (distance) as far as it has room. Returns how many there are. The distance is
    sqrt((b - (x, y))^2), as the all-pairs loop computes it. Each row of three cells is one run of
    ``by_cell``."""
    n = 0
    if side == 1:  # one cell: every body, already in index order
        for b in range(xy.shape[0]):
            n = consider(b, x, y, reach2, xy, out, out_d, row, n)
        take_roots(out_d, row, n)
        return n
    lo_x, hi_x = max(cx - 1, 0), min(cx + 1, side - 1)
    # the three rows' runs of by_cell walked as one loop: its exit is mispredicted once, not three times
    s0, e0 = row_run(cy - 1, lo_x, hi_x, side, first)
    s1, e1 = row_run(cy, lo_x, hi_x, side, first)
    s2, e2 = row_run(cy + 1, lo_x, hi_x, side, first)
    l0 = e0 - s0
    l01 = l0 + e1 - s1
    for q in range(l01 + e2 - s2):
        k = s0 + q + (s1 - e0 if q >= l0 else 0) + (s2 - e1 if q >= l01 else 0)
        n = consider(by_cell[k], x, y, reach2, xy, out, out_d, row, n)
    sort_by_index(out, out_d, row, min(n, out.shape[1]), True)
    return n


@compiled
def pair_with(i: int, m: int, reach2: float, xy: np.ndarray, sensing: Sensing) -> None:
    """Robots i and m: if within robot_sense_radius (squared distance below ``reach2``), each joins the
    other's near list with their distance (one square root for the pair, not one in each list)."""
    dx = xy[m, 0] - xy[i, 0]
    dy = xy[m, 1] - xy[i, 1]
    d2 = dx * dx + dy * dy
    if d2 < reach2:
        d = math.sqrt(d2)
        count = sensing.n_robots
        count[i] = add_if(m, d, True, sensing.near, sensing.near_d, i, count[i])
        count[m] = add_if(i, d, True, sensing.near, sensing.near_d, m, count[m])


@compiled
def pair_robots(i: int, reach2: float, world: World, sensing: Sensing) -> None:
    """One cell: robot i and every robot m > i, each pair once (so i's list is in index order)."""
    for m in range(i + 1, world.robot_xy.shape[0]):
        pair_with(i, m, reach2, world.robot_xy, sensing)


@compiled
def pair_forward(
    i: int, s0: int, e0: int, s1: int, e1: int, reach2: float, xy: np.ndarray, sensing: Sensing
) -> None:
    """Robot i and each robot of the runs by_cell[s0:e0] and [s1:e1]: those after it in its own cell and
    the cell to its right, and the three cells of the row above (``walk_grid``)."""
    by_cell = sensing.robots_by_cell
    l0 = e0 - s0
    for q in range(l0 + e1 - s1):  # the two runs walked as one loop, as in ``gather``
        pair_with(i, by_cell[s0 + q + (s1 - e0 if q >= l0 else 0)], reach2, xy, sensing)


@compiled
def walk_grid(side: int, sense_r2: float, robot_r2: float, world: World, sensing: Sensing) -> None:
    """Grid: the cells row by row, each cell's robots in ascending order (robots_by_cell), and for each
    robot its seen targets from the 3 x 3 cells around its own (``gather``: the walk knows the cell, so
    no cell column is computed) and its robot pairs, each pair found once, from whichever of the two
    robots comes first in the walk, which looks ahead only: the rest of its own cell, the next cell of its
    row and the three of the row above. Both near lists get the pair's distance, in the walk's order
    (``measure_distances`` sorts them)."""
    first, robots = sensing.robot_first, sensing.robots_by_cell
    robot_xy, target_xy = world.robot_xy, world.target_xy
    for cy in range(side):
        for cx in range(side):
            c = cy * side + cx
            e0 = first[cy * side + min(cx + 1, side - 1) + 1]
            s1, e1 = row_run(cy + 1, max(cx - 1, 0), min(cx + 1, side - 1), side, first)
            for s in range(first[c], first[c + 1]):
                i = robots[s]
                sensing.n_targets[i] = gather(
                    robot_xy[i, 0], robot_xy[i, 1], cx, cy, sense_r2, target_xy, side,
                    sensing.target_first, sensing.targets_by_cell, sensing.seen, sensing.seen_d, i,
                )  # fmt: skip
                pair_forward(i, s + 1, e0, s1, e1, robot_r2, robot_xy, sensing)


@compiled
def sort_by_index(out: np.ndarray, out_d: np.ndarray, row: int, n: int, roots: bool) -> None:
    """Insertion sort of a row's first n entries by index (the lists are short); with ``roots``, each
    squared distance replaced by its square root on the way (``take_roots`` in the same pass: one loop exit
    less to mispredict)."""
    for a in range(n):
        b, d = out[row, a], out_d[row, a]
        if roots:
            d = math.sqrt(d)
        k = a - 1
        while k >= 0 and out[row, k] > b:
            out[row, k + 1] = out[row, k]
            out_d[row, k + 1] = out_d[row, k]
            k -= 1
        out[row, k + 1] = b
        out_d[row, k + 1] = d


@compiled
def measure_distances(world: World, sensing: Sensing, p: KernelParams) -> bool:
    """Each robot's seen targets and near robots (and with evasive targets each target's pursuers) with
    their distances, from the positions at the start of the step. False if a list outgrew its room."""
    robot_xy, target_xy = world.robot_xy, world.target_xy
    n_r, n_t = robot_xy.shape[0], target_xy.shape[0]
    side = grid_side(n_r + n_t, p)
    per_metre = side / p.arena
    sense_r2, robot_r2 = (
        list_reach_squared(SEEN, p.sense_radius, sensing),
        list_reach_squared(NEAR, p.robot_sense_radius, sensing),
    )
    need = sensing.need
    need[SEEN] = 0
    need[NEAR] = 0
    for i in range(n_r):
        sensing.n_robots[i] = 0
    if side == 1:  # one cell: the all-pairs loop, each robot pair once (gather reads no grid either)
        for i in range(n_r):
            pair_robots(i, robot_r2, world, sensing)
        for i in range(n_r):
            sensing.n_targets[i] = gather(robot_xy[i, 0], robot_xy[i, 1], 0, 0, sense_r2, target_xy, 1,
                                          sensing.target_first, sensing.targets_by_cell, sensing.seen,
                                          sensing.seen_d, i)  # fmt: skip
            need[SEEN] = max(need[SEEN], sensing.n_targets[i])
            need[NEAR] = max(need[NEAR], sensing.n_robots[i])
    else:
        bin_bodies(robot_xy, side, per_metre, sensing.robot_cell, sensing.robot_first, sensing.robots_by_cell)
        bin_bodies(
            target_xy, side, per_metre, sensing.target_cell, sensing.target_first, sensing.targets_by_cell
        )
        walk_grid(side, sense_r2, robot_r2, world, sensing)
        for i in range(n_r):  # the pairs came in the walk's order
            sort_by_index(
                sensing.near, sensing.near_d, i, min(sensing.n_robots[i], sensing.near.shape[1]), False
            )
            need[SEEN] = max(need[SEEN], sensing.n_targets[i])
            need[NEAR] = max(need[NEAR], sensing.n_robots[i])
    need[PURSUERS] = 0
    if p.target_motion == EVASIVE:
        evade_r2 = list_reach_squared(PURSUERS, p.evade_radius, sensing)
        for j in range(n_t):
            x, y = target_xy[j, 0], target_xy[j, 1]
            cx, cy = cell_column(x, side, per_metre), cell_column(y, side, per_metre)
            n = gather(x, y, cx, cy, evade_r2, robot_xy, side, sensing.robot_first, sensing.robots_by_cell,
                       sensing.pursuers, sensing.pursuer_d, j)  # fmt: skip
            sensing.n_pursuers[j] = n
            need[PURSUERS] = max(need[PURSUERS], n)
    return (need[SEEN] <= sensing.seen.shape[1] and need[NEAR] <= sensing.near.shape[1]
            and need[PURSUERS] <= sensing.pursuers.shape[1])  # fmt: skip


@compiled
def distance_seen(m: int, j: int, sensing: Sensing) -> float:
    """Robot m's distance to target j if it observes j, else inf."""
    for k in range(sensing.n_targets[m]):
        if sensing.seen[m, k] == j:
            return sensing.seen_d[m, k]
    return np.inf


@compiled
def mask_bit(j: int) -> tuple[int, np.uint32]:
    """Target j's place in an observation mask: (word j // MASK_BITS, bit j % MASK_BITS of it)."""
    return j // MASK_BITS, np.uint32(1 << (j % MASK_BITS))


@compiled
def observe_targets(i: int, sensing: Sensing) -> None:
    """Robot i's observation mask; adds it to the observer count of every target it observes."""
    for w in range(sensing.observed.shape[1]):
        sensing.observed[i, w] = 0
    for k in range(sensing.n_targets[i]):
        j = sensing.seen[i, k]
        sensing.observers[j] += 1
        word, bit = mask_bit(j)
        sensing.observed[i, word] |= bit


@compiled
def shares_a_target(i: int, m: int, sensing: Sensing) -> bool:
    """Whether robots i and m observe a target in common (their observation masks overlap)."""
    for w in range(sensing.observed.shape[1]):
        if sensing.observed[i, w] & sensing.observed[m, w]:
            return True
    return False


@compiled
def compare_shared(i: int, m: int, sensing: Sensing) -> None:
    """Robots i and m detect each other and share a target: both are in conflict, and each is the farther
    if it is farther than the other from a target both observe."""
    sensing.conflict[i] = True
    sensing.conflict[m] = True
    for k in range(sensing.n_targets[i]):
        j = sensing.seen[i, k]
        word, bit = mask_bit(j)
        if sensing.observed[m, word] & bit:
            d_i, d_m = sensing.seen_d[i, k], distance_seen(m, j, sensing)
            if d_i > d_m:
                sensing.conflict_far[i] = True
            if d_m > d_i:
                sensing.conflict_far[m] = True


@compiled
def sense_robot(i: int, sensing: Sensing) -> None:
    """Robot i's observation mask, and its conflicts with the robots before it (each pair once, both
    flags): a detected robot observes a target this robot observes (it is within sense_radius of it: observing
    it means exactly that), and which of the two is the farther from such a target."""
    observe_targets(i, sensing)
    sensing.conflict[i] = False
    sensing.conflict_far[i] = False
    if sensing.n_targets[i] > 0:
        for q in range(sensing.n_robots[i]):
            m = sensing.near[i, q]
            if m >= i:  # the list is in index order: the rest come after i
                break
            if shares_a_target(i, m, sensing):
                compare_shared(i, m, sensing)


@compiled
def sense(world: World, sensing: Sensing, p: KernelParams) -> bool:
    """What every robot senses in this step; False (and nothing sensed) if a list outgrew its room."""
    if not measure_distances(world, sensing, p):
        return False
    sensing.observers[:] = 0
    for i in range(world.robot_xy.shape[0]):
        sense_robot(i, sensing)
    return True


@compiled
def learning_state(i: int, sensing: Sensing, p: KernelParams) -> int:
    """Robot i's learning state from what it senses (museum.model.states)."""
    return state_index(sensing.n_targets[i], sensing.n_robots[i], p.max_targets_state, p.max_robots_state)


@compiled
def add_step_metrics(sensing: Sensing, sums: np.ndarray) -> None:
    """Adds this step's tracked fraction, waste, tracked targets and busy robots to the running sums."""
    n_t = sensing.observers.shape[0]
    seen = 0
    waste = False
    for j in range(n_t):
        if sensing.observers[j] > 0:
            seen += 1
        if sensing.observers[j] > 1:
            waste = True
    busy = 0
    for i in range(sensing.n_targets.shape[0]):
        if sensing.n_targets[i] > 0:
            busy += 1
    sums[SUM_TRACK_FRACTION] += seen / n_t
    sums[SUM_WASTE_STEPS] += 1.0 if waste else 0.0
    sums[SUM_TRACKED] += seen
    sums[SUM_BUSY] += busy


# --- controllers: weight(i, t, state, sensing, memory, p) -> float --------------------------------------


@compiled
def adjust_weight(w: float, conflict: bool, was_conflict: bool, p: KernelParams) -> float:
    """One step of the all-/selective-adjust heuristic for one robot."""
    if conflict:
        if not p.decay_event or not was_conflict:
            return max(w * p.ratio, p.floor)
        return w
    if p.recovery_reset:
        return 1.0
    return w


@compiled
def apf_weight(i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams) -> float:
    """apf: weight 1 always."""
    return 1.0


@compiled
def all_adjust_weight(i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams) -> float:
    """all-adjust: every robot in conflict lowers its weight."""
    w = adjust_weight(memory.weight[i], sensing.conflict[i], memory.was_conflict[i], p)
    memory.was_conflict[i] = sensing.conflict[i]
    return w


@compiled
def selective_adjust_weight(
    i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams
) -> float:
    """selective-adjust: only the farther robot of a conflict lowers its weight."""
    w = adjust_weight(memory.weight[i], sensing.conflict_far[i], memory.was_conflict[i], p)
    memory.was_conflict[i] = sensing.conflict_far[i]
    return w


@compiled
def remember_onsets(t: int, sensing: Sensing, memory: Memory, p: KernelParams) -> None:
    """First arrival (M3): the step each robot began its unbroken observation of each target."""
    for i in range(memory.onset.shape[0]):
        k = 0  # walks robot i's seen list (ascending) beside j
        for j in range(memory.onset.shape[1]):
            if k < sensing.n_targets[i] and sensing.seen[i, k] == j:
                k += 1
                if memory.onset[i, j] < 0:
                    memory.onset[i, j] = t
            else:
                memory.onset[i, j] = -1


@compiled
def earns_tracking(i: int, t: int, sensing: Sensing, memory: Memory, p: KernelParams) -> bool:
    """Whether robot i earns TT in step t: it tracks a target ('every'); under 'first' (M3), a target no
    other observer began observing earlier, or one it has observed for contest_delay steps (>= 0)."""
    if not p.credit_first:
        return sensing.n_targets[i] > 0
    onset = memory.onset
    for j in range(onset.shape[1]):
        start = onset[i, j]
        if start < 0:
            continue
        if p.contest_delay >= 0 and t - start >= p.contest_delay:
            return True
        first = True
        for m in range(onset.shape[0]):
            if 0 <= onset[m, j] < start:
                first = False
        if first:
            return True
    return False


@compiled
def accumulate_rewards(i: int, t: int, sensing: Sensing, memory: Memory, p: KernelParams) -> None:
    """The time-based reward terms of this step: TT tracking a target, NR near a robot, WT in conflict."""
    if earns_tracking(i, t, sensing, memory, p):
        memory.reward_acc[i, R_TT] += p.reward_track_step
    if sensing.n_robots[i] > 0:
        memory.reward_acc[i, R_NR] += p.reward_near_robot_step
    if sensing.conflict[i]:
        memory.reward_acc[i, R_WT] += p.reward_waste_step


@compiled
def state_change_reward(prev_state: int, state: int, p: KernelParams) -> float:
    """SC: gained targets earn reward_sc_target each, gained robots cost reward_sc_robot each."""
    a_prev, b_prev = state_counts(prev_state, p.max_robots_state)
    m_now, n_now = state_counts(state, p.max_robots_state)
    return (m_now - a_prev) * p.reward_sc_target - (n_now - b_prev) * p.reward_sc_robot


@compiled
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


@compiled
def q_update(
    i: int, t: int, state: int, reward: float, memory: Memory, p: KernelParams
) -> tuple[float, bool]:
    """Q-learning update of robot i's current decision (unless its state is frozen), then the coordination
    rule. Returns (the updated value or NaN, whether the state froze)."""
    s0, a0 = memory.cur_state[i], memory.cur_action[i]
    q = memory.q[i]
    if memory.frozen[i, s0]:
        return np.nan, False
    best_next = q[state, 0]
    for a in range(1, q.shape[1]):
        best_next = max(best_next, q[state, a])
    discount = p.gamma
    if p.gamma_steps > 0:  # semi-MDP: discount by the interval's length
        discount = p.gamma ** ((t - memory.last_decision[i]) / p.gamma_steps)
    change = p.alpha * (reward + discount * best_next - q[s0, a0])
    q[s0, a0] += change
    memory.updates[i, s0, a0] += 1
    if p.coordination and should_freeze(q[s0], memory.updates[i, s0], a0, change, p):
        memory.frozen[i, s0] = True
        memory.freeze_step[i, s0] = t
        return q[s0, a0], True
    return q[s0, a0], False


@compiled
def select_action(q: np.ndarray, frozen: bool, explore: float, rng: np.ndarray) -> tuple[int, bool]:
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
        v = q[a] + uniform(rng, -explore, explore)
        if v > best:
            best = v
            chosen = a
    return chosen, chosen != greedy


@compiled
def record_decision(
    i: int, t: int, state: int, action: int, explored: bool, froze: bool, updated_q: float, sc: float,
    reward: float, memory: Memory,
) -> None:  # fmt: skip
    """One row of the decision record (DECISION_FIELDS, then the Q row of the new state), if it has room."""
    k = memory.n_decisions[0]
    if k >= memory.decisions.shape[0]:
        return
    row = memory.decisions[k]
    row[D_STEP] = t
    row[D_ROBOT] = i
    row[D_PREV_STATE] = memory.cur_state[i] if t > 0 else -1
    row[D_STATE] = state
    row[D_ACTION] = action
    row[D_WEIGHT] = memory.action_weights[action]
    row[D_EXPLORED] = 1.0 if explored else 0.0
    row[D_FROZEN] = 1.0 if memory.frozen[i, state] else 0.0
    row[D_FROZE_PREV] = 1.0 if froze else 0.0
    row[D_UPDATED_Q] = updated_q
    row[D_REWARD_TT] = memory.reward_acc[i, R_TT]
    row[D_REWARD_NR] = memory.reward_acc[i, R_NR]
    row[D_REWARD_SC] = sc
    row[D_REWARD_WT] = memory.reward_acc[i, R_WT]
    row[D_REWARD] = reward
    n_a = memory.q.shape[2]
    for a in range(n_a):
        row[N_DECISION_FIELDS + a] = memory.q[i, state, a]
    memory.n_decisions[0] = k + 1


@compiled
def decide(i: int, t: int, state: int, memory: Memory, p: KernelParams) -> None:
    """End robot i's current decision (reward, Q update, freeze) and choose the action of the next."""
    sc = 0.0
    reward = 0.0
    updated_q = np.nan
    froze = False
    if t > 0:
        sc = state_change_reward(memory.cur_state[i], state, p)
        acc = memory.reward_acc[i]
        reward = acc[R_TT] + acc[R_NR] + acc[R_WT] + sc
        updated_q, froze = q_update(i, t, state, reward, memory, p)
    action, explored = select_action(
        memory.q[i, state], memory.frozen[i, state], p.explore, memory.rng_explore
    )
    memory.visits[i, state] += 1
    record_decision(i, t, state, action, explored, froze, updated_q, sc, reward, memory)
    memory.cur_state[i] = state
    memory.cur_action[i] = action
    memory.last_decision[i] = t
    memory.reward_acc[i, :] = 0.0


@compiled
def reselect_interval(i: int, memory: Memory, p: KernelParams) -> int:
    """Steps between robot i's decisions in an unchanged state: N, or under M4 max(1, round(N / s_i^k))."""
    if p.reselect_speed_exponent == 0.0:
        return p.reselect_steps
    return max(
        1, int(math.floor(p.reselect_steps / memory.speed_factor[i] ** p.reselect_speed_exponent + 0.5))
    )


@compiled
def learn_weight(i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams) -> float:
    """learn: the weight of the current decision; a new decision on a state change or every reselect steps."""
    if t > 0:
        accumulate_rewards(i, t, sensing, memory, p)
    if (
        t == 0
        or state != memory.cur_state[i]
        or t - memory.last_decision[i] >= reselect_interval(i, memory, p)
    ):
        decide(i, t, state, memory, p)
    return memory.action_weights[memory.cur_action[i]]


@compiled
def external_weight(i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams) -> float:
    """The weight set from outside (``museum.env``): ``memory.weight[i]``; accumulates the reward terms."""
    accumulate_rewards(i, t, sensing, memory, p)
    return memory.weight[i]


@compiled
def controller_weight(i: int, t: int, state: int, sensing: Sensing, memory: Memory, p: KernelParams) -> float:
    """The weight of robot i from the controller of the mode (a new controller: one line here)."""
    if p.mode == APF:
        return apf_weight(i, t, state, sensing, memory, p)
    if p.mode == ALL:
        return all_adjust_weight(i, t, state, sensing, memory, p)
    if p.mode == SELECTIVE:
        return selective_adjust_weight(i, t, state, sensing, memory, p)
    if p.mode == LEARN:
        return learn_weight(i, t, state, sensing, memory, p)
    return external_weight(i, t, state, sensing, memory, p)


# --- the behaviour network: force terms, then velocity ---------------------------------------------------


@compiled
def attraction_profile(d: float, contact: float, repel_below: float, full_at: float) -> float:
    """Signed magnitude of a target's pull at distance d: -1..0 below repel_below, 0..1 up to full_at."""
    if d < repel_below:
        if repel_below <= contact:
            return -1.0
        return max(-1.0, (d - repel_below) / (repel_below - contact))
    if d < full_at:
        return (d - repel_below) / (full_at - repel_below)
    return 1.0


@compiled
def repulsion_profile(d: float, contact: float, sense_r: float, gain: float) -> float:
    """Magnitude of a detected robot's push: gain at contact, falling linearly to 0 at sense_r."""
    return gain * min(1.0, (sense_r - d) / (sense_r - contact))


@compiled
def add_attraction(
    fx: float, fy: float, i: int, w: float, world: World, sensing: Sensing, p: KernelParams
) -> tuple[float, float]:
    """Adds the pull of every detected target, scaled by the weight w."""
    contact = 2.0 * p.radius
    for k in range(sensing.n_targets[i]):
        j, d = sensing.seen[i, k], sensing.seen_d[i, k]
        if d > 0.0:
            g = w * attraction_profile(d, contact, p.attract_repel_below, p.attract_full_at) / d
            fx += g * (world.target_xy[j, 0] - world.robot_xy[i, 0])
            fy += g * (world.target_xy[j, 1] - world.robot_xy[i, 1])
    return fx, fy


@compiled
def add_repulsion(
    fx: float, fy: float, i: int, world: World, sensing: Sensing, p: KernelParams
) -> tuple[float, float]:
    """Adds the push of every detected robot."""
    contact = 2.0 * p.radius
    for k in range(sensing.n_robots[i]):
        m, d = sensing.near[i, k], sensing.near_d[i, k]
        if d > 0.0:
            g = repulsion_profile(d, contact, p.robot_sense_radius, p.robot_repulsion_gain) / d
            fx += g * (world.robot_xy[i, 0] - world.robot_xy[m, 0])
            fy += g * (world.robot_xy[i, 1] - world.robot_xy[m, 1])
    return fx, fy


@compiled
def add_walls(fx: float, fy: float, x: float, y: float, p: KernelParams) -> tuple[float, float]:
    """Adds each wall's push, rising linearly from 0 at wall_range to wall_gain at the wall."""
    if x < p.wall_range:
        fx += p.wall_gain * (p.wall_range - x) / p.wall_range
    if p.arena - x < p.wall_range:
        fx -= p.wall_gain * (p.wall_range - (p.arena - x)) / p.wall_range
    if y < p.wall_range:
        fy += p.wall_gain * (p.wall_range - y) / p.wall_range
    if p.arena - y < p.wall_range:
        fy -= p.wall_gain * (p.wall_range - (p.arena - y)) / p.wall_range
    return fx, fy


@compiled
def add_wander(fx: float, fy: float, heading: float, p: KernelParams) -> tuple[float, float]:
    """Adds the wander force along the robot's wander heading (used while no target is detected)."""
    return fx + p.wander_gain * math.cos(heading), fy + p.wander_gain * math.sin(heading)


@compiled
def force(i: int, w: float, world: World, sensing: Sensing, p: KernelParams) -> tuple[float, float]:
    """The behaviour network's force on robot i with attraction weight w (terms added in this order)."""
    fx, fy = add_attraction(0.0, 0.0, i, w, world, sensing, p)
    fx, fy = add_repulsion(fx, fy, i, world, sensing, p)
    fx, fy = add_walls(fx, fy, world.robot_xy[i, 0], world.robot_xy[i, 1], p)
    if sensing.n_targets[i] == 0:
        fx, fy = add_wander(fx, fy, world.wander_heading[i], p)
    return fx, fy


@compiled
def velocity(fx: float, fy: float, speed: float, p: KernelParams) -> tuple[float, float]:
    """Full speed along F once |F| >= full_speed_force, proportionally slower below it."""
    norm = math.sqrt(fx * fx + fy * fy)
    scale = speed / max(norm, p.full_speed_force) if norm > 1e-12 else 0.0
    return scale * fx, scale * fy


@compiled
def wrap_angle(a: float) -> float:
    """The angle a in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


@compiled
def inertia(vx: float, vy: float, i: int, world: World, p: KernelParams) -> tuple[float, float]:
    """Inertia (M1): robot i's unicycle body turns towards the wanted velocity (vx, vy) by at most
    max_turn_rate dt and changes its forward speed by at most max_accel dt (0: unbounded). It drives along
    its heading at the wanted speed times the cosine of the turn still left (0 while facing away)."""
    h = world.body_heading[i]
    wanted = math.sqrt(vx * vx + vy * vy)
    if wanted > 1e-12:
        goal = math.atan2(vy, vx)
        turn = wrap_angle(goal - h)
        if p.max_turn_rate > 0.0:
            turn = min(max(turn, -p.max_turn_rate * p.dt), p.max_turn_rate * p.dt)
        h += turn
        wanted *= max(0.0, math.cos(goal - h))
    now = math.sqrt(world.velocity[i, 0] * world.velocity[i, 0] + world.velocity[i, 1] * world.velocity[i, 1])
    change = wanted - now
    if p.max_accel > 0.0:
        change = min(max(change, -p.max_accel * p.dt), p.max_accel * p.dt)
    world.body_heading[i] = h
    return (now + change) * math.cos(h), (now + change) * math.sin(h)


@compiled
def forces(world: World, sensing: Sensing, memory: Memory, p: KernelParams) -> None:
    """Every robot's force in this step, into ``sensing.force``: all of them before any velocity (``drive``),
    so that the velocities' square roots and divisions, in a loop with no branch on what a robot senses,
    overlap from robot to robot instead of waiting behind each force's loops."""
    for i in range(world.robot_xy.shape[0]):
        sensing.force[i, 0], sensing.force[i, 1] = force(i, memory.weight[i], world, sensing, p)


@compiled
def drive(i: int, world: World, sensing: Sensing, p: KernelParams) -> None:
    """Robot i's velocity in this step from its force (``forces``): the behaviour network's, through its
    body when it has inertia."""
    vx, vy = velocity(sensing.force[i, 0], sensing.force[i, 1], world.speed[i], p)
    if p.max_accel > 0.0 or p.max_turn_rate > 0.0:
        vx, vy = inertia(vx, vy, i, world, p)
    world.velocity[i, 0] = vx
    world.velocity[i, 1] = vy


# --- motion ----------------------------------------------------------------------------------------------


@compiled
def move_robot(i: int, vx: float, vy: float, world: World, p: KernelParams) -> None:
    """Integrate robot i; a robot stopped by a wall turns its wander heading away from it."""
    lo, hi = p.radius, p.arena - p.radius
    x = world.robot_xy[i, 0] + vx * p.dt
    y = world.robot_xy[i, 1] + vy * p.dt
    h = world.wander_heading[i] + p.wander_turn_noise * standard_normal(world.rng_wander)
    if x < lo or x > hi:
        x = min(max(x, lo), hi)
        h = math.pi - h
    if y < lo or y > hi:
        y = min(max(y, lo), hi)
        h = -h
    world.robot_xy[i, 0] = x
    world.robot_xy[i, 1] = y
    world.wander_heading[i] = h


@compiled
def push_apart(i: int, m: int, world: World, p: KernelParams) -> None:
    """Body contact (M2): if robots i and m overlap, move them apart along the line between them, each by
    its share of the overlap, s_m^k / (s_i^k + s_m^k) for robot i (the faster motor yields less)."""
    dx = world.robot_xy[m, 0] - world.robot_xy[i, 0]
    dy = world.robot_xy[m, 1] - world.robot_xy[i, 1]
    d = math.sqrt(dx * dx + dy * dy)
    overlap = 2.0 * p.radius - d
    if overlap <= 0.0 or d <= 0.0:
        return
    strength_i = world.speed[i] ** p.contact_exponent
    strength_m = world.speed[m] ** p.contact_exponent
    share_i = strength_m / (strength_i + strength_m)
    lo, hi = p.radius, p.arena - p.radius
    push_i = overlap * share_i / d
    push_m = overlap * (1.0 - share_i) / d
    world.robot_xy[i, 0] = min(max(world.robot_xy[i, 0] - push_i * dx, lo), hi)
    world.robot_xy[i, 1] = min(max(world.robot_xy[i, 1] - push_i * dy, lo), hi)
    world.robot_xy[m, 0] = min(max(world.robot_xy[m, 0] + push_m * dx, lo), hi)
    world.robot_xy[m, 1] = min(max(world.robot_xy[m, 1] + push_m * dy, lo), hi)


@compiled
def resolve_contacts(world: World, p: KernelParams) -> None:
    """Body contact (M2): every overlapping pair pushed apart once, in index order."""
    n_r = world.robot_xy.shape[0]
    for i in range(n_r):
        for m in range(i + 1, n_r):
            push_apart(i, m, world, p)


@compiled
def reflect(x: float, y: float, h: float, lo: float, hi: float) -> tuple[float, float, float]:
    """Mirror a point that left [lo, hi]^2 back inside, and its heading with it."""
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
    return x, y, h


@compiled
def advance_target(j: int, h: float, speed: float, world: World, p: KernelParams) -> None:
    """Move target j a step along heading h at ``speed``, reflecting off the walls."""
    x = world.target_xy[j, 0] + speed * p.dt * math.cos(h)
    y = world.target_xy[j, 1] + speed * p.dt * math.sin(h)
    x, y, h = reflect(x, y, h, p.radius, p.arena - p.radius)
    world.target_xy[j, 0] = x
    world.target_xy[j, 1] = y
    world.target_heading[j] = h


@compiled
def random_walk_target(j: int, world: World, p: KernelParams) -> None:
    """random_walk: Gaussian heading noise at constant speed."""
    h = world.target_heading[j] + p.target_heading_noise * standard_normal(world.rng_targets)
    advance_target(j, h, p.target_speed, world, p)


@compiled
def straight_target(j: int, world: World, p: KernelParams) -> None:
    """straight: constant velocity (no draws)."""
    advance_target(j, world.target_heading[j], p.target_speed, world, p)


@compiled
def evasion(j: int, world: World, sensing: Sensing, p: KernelParams) -> tuple[float, float]:
    """Sum of repulsions from the robots within evade_radius of target j: each along robot -> target,
    falling linearly from 1 at contact to 0 at evade_radius (distances from the start of the step)."""
    fx = 0.0
    fy = 0.0
    for k in range(sensing.n_pursuers[j]):
        i, d = sensing.pursuers[j, k], sensing.pursuer_d[j, k]
        if d > 0.0:
            g = (p.evade_radius - d) / p.evade_radius / d
            fx += g * (world.target_xy[j, 0] - world.robot_xy[i, 0])
            fy += g * (world.target_xy[j, 1] - world.robot_xy[i, 1])
    return fx, fy


@compiled
def evasive_target(j: int, world: World, sensing: Sensing, p: KernelParams) -> None:
    """evasive: away from the sensed robots at up to evade_speed (|F| >= 1: full); otherwise random walk.
    The heading noise is drawn every step, so the target stream stays aligned across modes."""
    noise = p.target_heading_noise * standard_normal(world.rng_targets)
    fx, fy = evasion(j, world, sensing, p)
    norm = math.sqrt(fx * fx + fy * fy)
    if norm > 1e-12:
        advance_target(j, math.atan2(fy, fx), p.evade_speed * min(1.0, norm), world, p)
    else:
        advance_target(j, world.target_heading[j] + noise, p.target_speed, world, p)


@compiled
def waypoint_target(j: int, world: World, p: KernelParams) -> None:
    """waypoints: walk to the goal exhibit; on arrival dwell uniform(0, 2 dwell_mean) s, then walk to
    another exhibit chosen uniformly."""
    if world.target_dwell[j] > 0:
        world.target_dwell[j] -= 1
        return
    g = world.target_goal[j]
    dx = world.exhibits[g, 0] - world.target_xy[j, 0]
    dy = world.exhibits[g, 1] - world.target_xy[j, 1]
    d = math.sqrt(dx * dx + dy * dy)
    reach = p.target_speed * p.dt
    if d > reach:
        world.target_xy[j, 0] += reach * dx / d
        world.target_xy[j, 1] += reach * dy / d
        world.target_heading[j] = math.atan2(dy, dx)
        return
    world.target_xy[j, 0] = world.exhibits[g, 0]
    world.target_xy[j, 1] = world.exhibits[g, 1]
    world.target_dwell[j] = int(uniform(world.rng_targets, 0.0, 2.0 * p.dwell_mean) / p.dt)
    n_e = world.exhibits.shape[0]
    world.target_goal[j] = (g + 1 + int(next_double(world.rng_targets) * (n_e - 1))) % n_e


@compiled
def move_targets(world: World, sensing: Sensing, p: KernelParams) -> None:
    """Every target by its motion model (targets.motion)."""
    for j in range(world.target_xy.shape[0]):
        if p.target_motion == RANDOM_WALK:
            random_walk_target(j, world, p)
        elif p.target_motion == STRAIGHT:
            straight_target(j, world, p)
        elif p.target_motion == WAYPOINTS:
            waypoint_target(j, world, p)
        else:
            evasive_target(j, world, sensing, p)


# --- observations for museum.env -------------------------------------------------------------------------


@entry_point
def observe(world: World, sensing: Sensing, state: np.ndarray, p: KernelParams) -> bool:
    """Sense at the current positions and write each robot's learning state (the env's 'paper' view);
    False if a sensing list outgrew its room (see ``grown``)."""
    if not sense(world, sensing, p):
        return False
    for i in range(world.robot_xy.shape[0]):
        state[i] = learning_state(i, sensing, p)
    return True


@compiled
def local_observation(world: World, sensing: Sensing, p: KernelParams, out: np.ndarray) -> None:
    """The env's 'local' view, one row per robot: (dx, dy) of each target in target order and of each other
    robot in robot order, zero where not sensed, then the robot's own velocity (after ``observe``)."""
    n_r, n_t = world.robot_xy.shape[0], world.target_xy.shape[0]
    for i in range(n_r):
        for k in range(out.shape[1]):
            out[i, k] = 0.0
        for k in range(sensing.n_targets[i]):
            j = sensing.seen[i, k]
            out[i, 2 * j] = world.target_xy[j, 0] - world.robot_xy[i, 0]
            out[i, 2 * j + 1] = world.target_xy[j, 1] - world.robot_xy[i, 1]
        for k in range(sensing.n_robots[i]):
            m = sensing.near[i, k]
            col = 2 * n_t + 2 * (m if m < i else m - 1)  # the other robots in robot order
            out[i, col] = world.robot_xy[m, 0] - world.robot_xy[i, 0]
            out[i, col + 1] = world.robot_xy[m, 1] - world.robot_xy[i, 1]
        out[i, 2 * (n_t + n_r - 1)] = world.velocity[i, 0]
        out[i, 2 * (n_t + n_r - 1) + 1] = world.velocity[i, 1]


# --- the loop --------------------------------------------------------------------------------------------


@compiled
def record_step(
    t: int, world: World, sensing: Sensing, memory: Memory, state: np.ndarray, rec: Record
) -> None:
    """The full-rate record of step t (positions at its start)."""
    for i in range(world.robot_xy.shape[0]):
        for w in range(sensing.observed.shape[1]):
            rec.observed[t, i, w] = sensing.observed[i, w]
        rec.weight[t, i] = memory.weight[i]
        rec.state[t, i] = state[i]
        rec.robot_xy[t, i, 0] = world.robot_xy[i, 0]
        rec.robot_xy[t, i, 1] = world.robot_xy[i, 1]
    for j in range(world.target_xy.shape[0]):
        rec.target_xy[t, j, 0] = world.target_xy[j, 0]
        rec.target_xy[t, j, 1] = world.target_xy[j, 1]


@entry_point
def run_kernel(
    p: KernelParams, t_start: int, t_end: int, world: World, sensing: Sensing, memory: Memory,
    state: np.ndarray, sums: np.ndarray, rec: Record,
) -> int:  # fmt: skip
    """Run steps ``t_start`` to ``t_end - 1``: sense, metrics, each robot's weight from its controller,
    force and velocity (through the body), then move robots (and resolve contacts) and targets. ``state``
    (n_r,) int64 receives each robot's learning state, ``sums`` (N_SUMS,) the metric sums; ``rec`` is
    written when it has rows. Returns the first step not run: t_end, or the step whose sensing outgrew a
    list (nothing of it done; ``run_steps`` grows the lists and goes on)."""
    n_r = world.robot_xy.shape[0]
    recording = rec.robot_xy.shape[0] > 0
    for t in range(t_start, t_end):
        if not sense(world, sensing, p):
            return t
        add_step_metrics(sensing, sums)
        if p.credit_first:
            remember_onsets(t, sensing, memory, p)
        for i in range(n_r):
            state[i] = learning_state(i, sensing, p)
            memory.weight[i] = controller_weight(i, t, state[i], sensing, memory, p)
        if recording:
            record_step(t, world, sensing, memory, state, rec)
        if not p.external_velocity:
            forces(world, sensing, memory, p)
            for i in range(n_r):
                drive(i, world, sensing, p)
        for i in range(n_r):
            move_robot(i, world.velocity[i, 0], world.velocity[i, 1], world, p)
        if p.contact_push:
            resolve_contacts(world, p)
        move_targets(world, sensing, p)
    return t_end


@entry_point
def env_step(
    p: KernelParams, t_start: int, t_end: int, world: World, sensing: Sensing, memory: Memory,
    state: np.ndarray, prev_state: np.ndarray, sums: np.ndarray, rec: Record, rewards: np.ndarray,
    local: np.ndarray, resumed: bool,
) -> int:  # fmt: skip
    """One step of ``museum.env``: the loop over the held steps, then what the agents see and earn --
    ``rewards`` (n_r, 4) the paper's reward terms in the decision record's order (TT, NR, SC, WT): TT, NR
    and WT summed over the steps, SC for the change of state from ``state`` before the step (kept in the
    scratch ``prev_state``) to ``state`` after it; ``local`` (n_r, dim or 0) the local view. Returns -1, or
    the step to resume from (``resumed=True``) once ``grown`` has made room for a sensing list that
    outgrew it."""
    if not resumed:
        for i in range(state.shape[0]):
            prev_state[i] = state[i]
    reached = run_kernel(p, t_start, t_end, world, sensing, memory, state, sums, rec)
    if reached < t_end or not observe(world, sensing, state, p):
        return reached
    for i in range(state.shape[0]):
        acc = memory.reward_acc[i]
        rewards[i, 0] = acc[R_TT]
        rewards[i, 1] = acc[R_NR]
        rewards[i, 2] = state_change_reward(prev_state[i], state[i], p)
        rewards[i, 3] = acc[R_WT]
        acc[:] = 0.0
    if local.shape[0] > 0:
        local_observation(world, sensing, p, local)
    return -1


# --- from Python: the loops above, with room made whenever a sensing list outgrows it ---------------------


def run_steps(
    p: KernelParams, t_start: int, t_end: int, world: World, sensing: Sensing, memory: Memory,
    state: np.ndarray, sums: np.ndarray, rec: Record,
) -> Sensing:  # fmt: skip
    """``run_kernel`` over steps t_start to t_end - 1, growing the sensing lists as often as a step needs
    (the result is the same as with room enough from the start). Returns the sensing it ended with."""
    t = t_start
    while (t := run_kernel(p, t, t_end, world, sensing, memory, state, sums, rec)) < t_end:
        sensing = grown(sensing)
    return sensing


def observe_grown(world: World, sensing: Sensing, state: np.ndarray, p: KernelParams) -> Sensing:
    """``observe``, growing the sensing lists until they have room. Returns the sensing it ended with."""
    while not observe(world, sensing, state, p):
        sensing = grown(sensing)
    return sensing


# last, after every compiled function: the values above are frozen into the compiled code, and numba's
# cache would keep old ones when another file changes them (museum.model.jit_cache)
flush_if_changed(globals())
