"""The compiled kernel's data, without the compiler: its parameters and state (NamedTuples of scalars
and arrays), the mode and motion codes, the decision record's columns, and the sensing scratch layout.

``museum.model.kernel`` compiles the model over these; a process that only plans, checks or reports jobs (a
sweep's main process, the analysis) imports this module and never loads numba.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from museum.config import FREEZE_RULES, KERNEL_MODES, OUTSIDE_MODES, TARGET_MOTIONS
from museum.model.metrics import mask_words

EXTERNAL = len(KERNEL_MODES)
"""mode code of the weight or velocity set from outside the loop (museum.env; mode=policy)"""
MODE_CODES = {
    **{name: code for code, name in enumerate(KERNEL_MODES)},
    **dict.fromkeys(OUTSIDE_MODES, EXTERNAL),
}
APF, ALL, SELECTIVE, LEARN = (MODE_CODES[m] for m in ("apf", "all", "selective", "learn"))
MOTION_CODES = {name: code for code, name in enumerate(TARGET_MOTIONS)}
RANDOM_WALK, EVASIVE, WAYPOINTS, STRAIGHT = (
    MOTION_CODES[m] for m in ("random_walk", "evasive", "waypoints", "straight")
)
FREEZE_CODES = {name: code for code, name in enumerate(FREEZE_RULES)}
FREEZE_MEAN, FREEZE_UPDATED, FREEZE_SECOND = (FREEZE_CODES[r] for r in ("mean", "updated", "second"))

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
VELOCITY_COLUMNS = 2
"""columns after the fields in an outside velocity policy's decision record: its action (vx, vy)"""
# the same columns as constants the compiled loop can use (tests/model/test_kernel.py holds them to the names)
(D_STEP, D_ROBOT, D_PREV_STATE, D_STATE, D_ACTION, D_WEIGHT, D_EXPLORED, D_FROZEN, D_FROZE_PREV, D_UPDATED_Q,
 D_REWARD_TT, D_REWARD_NR, D_REWARD_SC, D_REWARD_WT, D_REWARD) = range(N_DECISION_FIELDS)  # fmt: skip


class KernelParams(NamedTuple):
    """Every scalar of the model, flattened from the config (``museum.model.episode.kernel_params``). Each
    field has its config field's name (``targets.speed`` as ``target_speed``), but those in
    ``COMPUTED_PARAMS``."""

    arena: float
    radius: float
    sense_radius: float
    robot_sense_radius: float
    dt: float
    target_motion: int
    target_speed: float
    target_heading_noise: float
    evade_radius: float
    evade_speed: float
    dwell_mean: float
    wander_turn_noise: float
    wander_gain: float
    full_speed_force: float
    attract_repel_below: float
    attract_full_at: float
    robot_repulsion_gain: float
    wall_range: float
    wall_gain: float
    max_accel: float
    max_turn_rate: float
    contact_push: bool
    contact_exponent: float
    external_velocity: bool
    mode: int
    ratio: float
    decay_event: bool
    floor: float
    recovery_reset: bool
    coordination: bool
    alpha: float
    gamma: float
    reselect_steps: int
    explore: float
    freeze_margin: float
    freeze_rule: int
    freeze_min_updates: int
    freeze_tolerance: float
    gamma_steps: int
    credit_first: bool
    contest_delay: int
    reselect_speed_exponent: float
    reward_track_step: float
    reward_near_robot_step: float
    reward_sc_target: float
    reward_sc_robot: float
    reward_waste_step: float
    max_targets_state: int
    max_robots_state: int


COMPUTED_PARAMS = {
    "radius": "scenario.body_diameter / 2",
    "robot_sense_radius": "scenario.robot_sense_radius, or scenario.sense_radius when that is null",
    "target_motion": "targets.motion's code (MOTION_CODES)",
    "dwell_mean": "targets.dwell, the mean of a waypoint target's dwell",
    "external_velocity": "whether a policy gives the velocities (museum.config.velocity_policy)",
    "mode": "mode.name's code (MODE_CODES)",
    "decay_event": 'mode.decay == "event"',
    "recovery_reset": 'mode.recovery == "reset"',
    "freeze_rule": "learn.freeze_rule's code (FREEZE_CODES)",
    "credit_first": 'learn.tracking_credit == "first"',
    "reward_track_step": "learn.reward_track x learn.time_unit: TT per step",
    "reward_near_robot_step": "learn.reward_near_robot x learn.time_unit: NR per step",
    "reward_waste_step": "learn.reward_waste x learn.time_unit: WT per step",
}
"""the kernel's parameters that are not one config field under its own name, and what each is"""


STREAM_STATE_HI, STREAM_STATE_LO, STREAM_INC_HI, STREAM_INC_LO = range(4)
"""a random stream in the kernel: the (4,) uint64 state of a PCG64 bit generator (``museum.model.pcg64``), its
128-bit state and increment as high and low halves"""


def stream_state(rng: np.random.Generator | None) -> np.ndarray:
    """A copy of a numpy PCG64 Generator's state as the kernel's stream: the kernel then draws what the
    Generator would, and the Generator itself stays where it was. (The kernel draws 64 bits at a time, which
    numpy draws past a half-used 32-bit buffer, so that buffer is not carried.) None (a stream that is never
    drawn from): zeros."""
    stream = np.zeros(4, dtype=np.uint64)
    if rng is None:
        return stream
    state = rng.bit_generator.state
    if state["bit_generator"] != "PCG64":
        raise ValueError(f"the kernel draws as numpy's PCG64, not {state['bit_generator']}")
    low = (1 << 64) - 1
    inner = state["state"]
    stream[STREAM_STATE_HI], stream[STREAM_STATE_LO] = inner["state"] >> 64, inner["state"] & low
    stream[STREAM_INC_HI], stream[STREAM_INC_LO] = inner["inc"] >> 64, inner["inc"] & low
    return stream


class World(NamedTuple):
    """The bodies, their motion memory and the two motion streams (arrays updated in place)."""

    speed: np.ndarray  # (n_r,) m/s
    robot_xy: np.ndarray  # (n_r, 2)
    wander_heading: np.ndarray  # (n_r,)
    velocity: np.ndarray  # (n_r, 2) each robot's velocity in the last step (input with external_velocity)
    body_heading: np.ndarray  # (n_r,) the unicycle body's heading (inertia, M1; unused otherwise)
    target_xy: np.ndarray  # (n_t, 2)
    target_heading: np.ndarray  # (n_t,)
    target_goal: np.ndarray  # (n_t,) int64 exhibit a waypoint target walks to
    target_dwell: np.ndarray  # (n_t,) int64 steps a waypoint target still stays at its exhibit
    exhibits: np.ndarray  # (n_e, 2) the waypoint model's fixed points (0 rows otherwise)
    rng_targets: np.ndarray  # (4,) uint64 the targets' random stream (stream_state)
    rng_wander: np.ndarray  # (4,) uint64 the robots' wander stream


class Memory(NamedTuple):
    """Every controller's memory from one step to the next (so an episode can run in chunks and return to
    Python in between, where signals are handled, with exactly the result of one call over every step)."""

    weight: np.ndarray  # (n_r,) weight used in the last step (the adjust heuristics' w; the env's input)
    was_conflict: np.ndarray  # (n_r,) bool in conflict in the previous step (event decay)
    action_weights: np.ndarray  # (n_a,) attraction weight of each learning action
    q: np.ndarray  # (n_r, n_s, n_a)
    frozen: np.ndarray  # (n_r, n_s) bool
    freeze_step: np.ndarray  # (n_r, n_s) int64, -1 = never
    visits: np.ndarray  # (n_r, n_s) int64 decisions taken in each state
    updates: np.ndarray  # (n_r, n_s, n_a) int64 Q updates of each state-action
    cur_state: np.ndarray  # (n_r,) int64 learning state of the current decision
    cur_action: np.ndarray  # (n_r,) int64 action of the current decision
    last_decision: np.ndarray  # (n_r,) int64 step of the current decision
    reward_acc: np.ndarray  # (n_r, 3) reward terms TT, NR, WT accumulated since the current decision
    onset: np.ndarray  # (n_r, n_t) int64 step robot i began observing target j without a break, -1 = not (M3)
    speed_factor: np.ndarray  # (n_r,) each robot's speed factor (its decision timing under M4)
    decisions: np.ndarray  # (capacity or 0, N_DECISION_FIELDS + n_a) decision record
    n_decisions: np.ndarray  # (1,) int64 rows of the decision record written
    rng_explore: np.ndarray  # (4,) uint64 the learners' exploration stream (stream_state)


class Record(NamedTuple):
    """Full-rate record of an episode, indexed by step (0 rows: not recording)."""

    robot_xy: np.ndarray  # (steps, n_r, 2) float32
    target_xy: np.ndarray  # (steps, n_t, 2) float32
    observed: np.ndarray  # (steps, n_r, words) uint32
    weight: np.ndarray  # (steps, n_r) float32
    state: np.ndarray  # (steps, n_r) uint8


class Sensing(NamedTuple):
    """What every robot senses in one step, from the positions at its start (scratch, rewritten each step).

    Distances are found through a uniform grid of cells wider than the largest sensing radius (a cell
    list), so a step costs O(n) rather than O(n^2). What each body senses is a list sorted by index, so
    that every force sums its terms in the order of the all-pairs loop of ``museum.model.reference`` and gives
    the same floats, bit for bit. A list that outgrows its capacity stops the step before anything moves
    (``sense`` returns False) and ``grown`` makes room: see ``run_steps``."""

    # the grid (filled only when it has more than one cell: ``bin_bodies``)
    robot_cell: np.ndarray  # (n_r,) int64 grid cell of each robot
    robot_first: np.ndarray  # (n_r + n_t + 1,) int64 cell c's robots are robots_by_cell[first[c]:first[c+1]]
    robots_by_cell: np.ndarray  # (n_r,) int64 robot indices, by cell, ascending within a cell
    target_cell: np.ndarray  # (n_t,) int64 grid cell of each target
    target_first: np.ndarray  # (n_r + n_t + 1,) int64 the same for targets
    targets_by_cell: np.ndarray  # (n_t,) int64
    seen: np.ndarray  # (n_r, capacity) int64 targets each robot observes (d < sense_radius), ascending
    seen_d: np.ndarray  # (n_r, capacity) their distances
    near: np.ndarray  # (n_r, capacity) int64 robots each robot detects (d < robot_sense_radius), ascending
    near_d: np.ndarray  # (n_r, capacity) their distances
    pursuers: np.ndarray  # (n_t, capacity) int64 robots within evade_radius of each target (evasive only)
    pursuer_d: np.ndarray  # (n_t, capacity) their distances
    n_pursuers: np.ndarray  # (n_t,) int64
    need: np.ndarray  # (3,) int64 the longest seen, near and pursuers list of the step (for ``grown``)
    reach: np.ndarray  # (3, 2) each list's radius and its squared-distance threshold (once per radius)
    n_targets: np.ndarray  # (n_r,) int64 targets detected (the length of each seen list)
    n_robots: np.ndarray  # (n_r,) int64 robots detected (the length of each near list)
    conflict: np.ndarray  # (n_r,) bool a detected robot observes a target this robot observes
    conflict_far: np.ndarray  # (n_r,) bool ... and this robot is the farther of the two from it
    observed: np.ndarray  # (n_r, words) uint32: bit j % 32 of word j // 32 = robot observes target j
    observers: np.ndarray  # (n_t,) int64 robots observing each target
    force: np.ndarray  # (n_r, 2) the behaviour network's force on each robot (``forces``, then ``drive``)


SEEN, NEAR, PURSUERS = 0, 1, 2
"""the lists of ``Sensing.need``"""
INITIAL_CAPACITY = 32
"""each list's room at first (a team of up to 33 never outgrows it)"""
BODIES_PER_CELL = 1
"""the grid is no finer than this many bodies per cell on average (measured: 1 beat 2 and 4 at 768 robots
by a quarter, docs/performance.md)"""
GRID_MIN_SIDE = 4
"""a grid of fewer columns is one cell, the all-pairs loop: its 3 x 3 walk would visit most of the arena
anyway (so a team of under 16 bodies is always one cell)"""


def sensing_layout(n_r: int, n_t: int, capacity: tuple[int, int, int] | None = None) -> dict:
    """Shape and dtype of each Sensing array; ``capacity`` is the room of the seen, near and pursuers lists
    (INITIAL_CAPACITY, or all there are, by default)."""
    if capacity is None:
        capacity = (min(n_t, INITIAL_CAPACITY), min(n_r - 1, INITIAL_CAPACITY), min(n_r, INITIAL_CAPACITY))
    c_seen, c_near, c_pursuers = (max(1, c) for c in capacity)
    n_first = n_r + n_t + 1  # grid_side keeps side^2 <= (n_r + n_t) / BODIES_PER_CELL
    i64, f64 = np.int64, np.float64
    return {
        "robot_cell": ((n_r,), i64),
        "robot_first": ((n_first,), i64),
        "robots_by_cell": ((n_r,), i64),
        "target_cell": ((n_t,), i64),
        "target_first": ((n_first,), i64),
        "targets_by_cell": ((n_t,), i64),
        "seen": ((n_r, c_seen), i64),
        "seen_d": ((n_r, c_seen), f64),
        "near": ((n_r, c_near), i64),
        "near_d": ((n_r, c_near), f64),
        "pursuers": ((n_t, c_pursuers), i64),
        "pursuer_d": ((n_t, c_pursuers), f64),
        "n_pursuers": ((n_t,), i64),
        "need": ((3,), i64),
        "reach": ((3, 2), f64),
        "n_targets": ((n_r,), i64),
        "n_robots": ((n_r,), i64),
        "conflict": ((n_r,), np.bool_),
        "conflict_far": ((n_r,), np.bool_),
        "observed": ((n_r, mask_words(n_t)), np.uint32),
        "observers": ((n_t,), i64),
        "force": ((n_r, 2), f64),
    }


def new_sensing(n_r: int, n_t: int, capacity: tuple[int, int, int] | None = None) -> Sensing:
    """Scratch arrays of the sensing step (``sensing_layout``)."""
    return Sensing(
        **{
            name: np.zeros(shape, dtype)
            for name, (shape, dtype) in sensing_layout(n_r, n_t, capacity).items()
        }
    )


def grown(sensing: Sensing) -> Sensing:
    """New scratch with twice the room of every list the last step outgrew (``sense`` returned False)."""
    n_r, n_t = sensing.n_targets.shape[0], sensing.observers.shape[0]
    rooms = (sensing.seen.shape[1], sensing.near.shape[1], sensing.pursuers.shape[1])
    capacity = tuple(
        2 * int(need) if need > room else room for need, room in zip(sensing.need, rooms, strict=True)
    )
    return new_sensing(n_r, n_t, capacity)
