"""Run one episode: config -> initial scene and random streams -> compiled loop -> result.

Episode k of a configuration depends only on (seed, k). Four independent streams are spawned from
``SeedSequence(seed, spawn_key=(k,))``: initial placement, targets, wander, exploration. Targets draw only
from their own stream and are placed first, so every mode (and every team size) sees the same target
trajectories in episode k.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from museum.config import (
    AdjustMode,
    Config,
    ConfigError,
    LearnMode,
    PolicyMode,
    config_columns,
    identity,
    speed_factors,
    velocity_policy,
)
from museum.model import states
from museum.model.kernel_data import (
    FREEZE_CODES,
    MODE_CODES,
    MOTION_CODES,
    N_DECISION_FIELDS,
    VELOCITY_COLUMNS,
    KernelParams,
    Memory,
    Record,
    World,
    new_sensing,
    sensing_layout,
    stream_state,
)
from museum.model.metrics import METRIC_NAMES, N_SUMS, learned_weight_summary, mask_words, metrics_from_sums
from museum.model.provenance import code_version


@dataclass
class Streams:
    """The four random streams of one episode."""

    init: np.random.Generator
    targets: np.random.Generator
    wander: np.random.Generator
    explore: np.random.Generator


def episode_streams(seed: int, episode: int) -> Streams:
    """The random streams of episode ``episode`` under ``seed``."""
    children = np.random.SeedSequence(seed, spawn_key=(episode,)).spawn(4)
    return Streams(*(np.random.default_rng(c) for c in children))


@dataclass
class Scene:
    """Initial state of an episode: positions (m) and headings (rad)."""

    robot_xy: np.ndarray
    target_xy: np.ndarray
    target_heading: np.ndarray
    wander_heading: np.ndarray
    exhibits: np.ndarray  # (n_e, 2) the waypoint model's fixed points; (0, 2) for the other models
    target_goal: np.ndarray  # (n_t,) int64 first exhibit of each waypoint target


PLACEMENT_TRIES = 1000
"""rejected draws allowed per body before placement gives up (the arena is then too crowded)"""


class PlacementGrid:
    """Bodies placed so far, bucketed in square cells one diameter wide: a new body can only overlap a
    body in its own or one of the 8 neighbouring cells, so each test is O(1) instead of O(bodies)."""

    def __init__(self, diameter: float):
        self.diameter = diameter
        self.cells: dict[tuple[int, int], list[np.ndarray]] = {}

    def _cell(self, xy: np.ndarray) -> tuple[int, int]:
        return int(xy[0] // self.diameter), int(xy[1] // self.diameter)

    def is_free(self, xy: np.ndarray) -> bool:
        cx, cy = self._cell(xy)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for other in self.cells.get((cx + dx, cy + dy), ()):
                    if np.hypot(*(xy - other)) < self.diameter:
                        return False
        return True

    def add(self, xy: np.ndarray) -> None:
        self.cells.setdefault(self._cell(xy), []).append(xy)


def place_bodies(
    rng: np.random.Generator, n: int, arena: float, diameter: float, placed: PlacementGrid
) -> np.ndarray:
    """Uniform positions inside the walls, rejecting any that overlaps a body already placed."""
    out = np.empty((n, 2))
    r = diameter / 2
    for i in range(n):
        for _ in range(PLACEMENT_TRIES):
            xy = rng.uniform(r, arena - r, size=2)
            if placed.is_free(xy):
                break
        else:
            raise ConfigError(
                f"could not place body {i + 1} of {n} without overlap in {PLACEMENT_TRIES} tries: "
                f"scenario.arena={arena} is too crowded for bodies of diameter {diameter}; use a larger arena."
            )
        placed.add(xy)
        out[i] = xy
    return out


def initial_scene(cfg: Config, streams: Streams) -> Scene:
    """Targets first (so they do not depend on the team), then robots, none overlapping."""
    s = cfg.scenario
    placed = PlacementGrid(s.body_diameter)
    target_xy = place_bodies(streams.init, s.n_targets, s.arena, s.body_diameter, placed)
    robot_xy = place_bodies(streams.init, s.n_robots, s.arena, s.body_diameter, placed)
    target_heading = streams.targets.uniform(-np.pi, np.pi, size=s.n_targets)
    wander_heading = streams.wander.uniform(-np.pi, np.pi, size=s.n_robots)
    exhibits = np.empty((0, 2))
    target_goal = np.zeros(s.n_targets, dtype=np.int64)
    if cfg.targets.motion == "waypoints":  # drawn after the headings: the other models' streams are unchanged
        r = s.body_diameter / 2
        exhibits = streams.targets.uniform(r, s.arena - r, size=(cfg.targets.exhibits, 2))
        target_goal = streams.targets.integers(0, cfg.targets.exhibits, size=s.n_targets).astype(np.int64)
    return Scene(robot_xy, target_xy, target_heading, wander_heading, exhibits, target_goal)


def kernel_params(cfg: Config) -> KernelParams:
    """Flatten the config into the kernel's scalars."""
    s, b, m = cfg.scenario, cfg.behaviour, cfg.mode
    adjust = m if isinstance(m, AdjustMode) else AdjustMode()
    learn = cfg.learn
    return KernelParams(
        arena=float(s.arena),
        radius=float(s.body_diameter) / 2,
        sense_radius=float(s.sense_radius),
        robot_sense_radius=float(
            s.robot_sense_radius if s.robot_sense_radius is not None else s.sense_radius
        ),
        dt=float(s.dt),
        target_motion=MOTION_CODES[cfg.targets.motion],
        target_speed=float(cfg.targets.speed),
        target_heading_noise=float(cfg.targets.heading_noise),
        evade_radius=float(cfg.targets.evade_radius),
        evade_speed=float(cfg.targets.evade_speed),
        dwell_mean=float(cfg.targets.dwell),
        wander_turn_noise=float(b.wander_turn_noise),
        wander_gain=float(b.wander_gain),
        full_speed_force=float(b.full_speed_force),
        attract_repel_below=float(b.attract_repel_below),
        attract_full_at=float(b.attract_full_at),
        robot_repulsion_gain=float(b.robot_repulsion_gain),
        wall_range=float(b.wall_range),
        wall_gain=float(b.wall_gain),
        max_accel=float(b.max_accel),
        max_turn_rate=float(b.max_turn_rate),
        contact_push=bool(b.contact_push),
        contact_exponent=float(b.contact_exponent),
        external_velocity=velocity_policy(cfg),
        mode=MODE_CODES[m.name],
        ratio=float(adjust.ratio),
        decay_event=adjust.decay == "event",
        floor=float(adjust.floor),
        recovery_reset=adjust.recovery == "reset",
        coordination=bool(isinstance(m, LearnMode) and m.coordination),
        alpha=float(learn.alpha),
        gamma=float(learn.gamma),
        reselect_steps=int(learn.reselect_steps),
        explore=float(learn.explore),
        freeze_margin=float(learn.freeze_margin),
        freeze_rule=FREEZE_CODES[learn.freeze_rule],
        freeze_min_updates=int(learn.freeze_min_updates),
        freeze_tolerance=float(learn.freeze_tolerance),
        gamma_steps=int(learn.gamma_steps),
        credit_first=learn.tracking_credit == "first",
        contest_delay=int(learn.contest_delay),
        reselect_speed_exponent=float(learn.reselect_speed_exponent),
        reward_track_step=float(learn.reward_track) * learn.time_unit,
        reward_near_robot_step=float(learn.reward_near_robot) * learn.time_unit,
        reward_sc_target=float(learn.reward_sc_target),
        reward_sc_robot=float(learn.reward_sc_robot),
        reward_waste_step=float(learn.reward_waste) * learn.time_unit,
        max_targets_state=int(learn.max_targets_state),
        max_robots_state=int(learn.max_robots_state),
    )


def action_weights(cfg: Config) -> np.ndarray:
    """Attraction weight of each learning action (a single weight 1 for the other modes)."""
    if isinstance(cfg.mode, LearnMode):
        return np.asarray(cfg.learn.weights, dtype=np.float64)
    return np.ones(1)


def state_index(cfg: Config, targets: int, robots: int) -> int:
    """Index of the learning state (targets, robots) after capping (museum.model.states)."""
    return states.state_index(targets, robots, cfg.learn.max_targets_state, cfg.learn.max_robots_state)


@dataclass
class Trace:
    """Full-rate record of an episode (what the logs store)."""

    robot_xy: np.ndarray  # (steps, n_r, 2) float32, m, at the start of each step
    target_xy: np.ndarray  # (steps, n_t, 2) float32
    observed: np.ndarray  # (steps, n_r, words) uint32, bit j % 32 of word j // 32 = robot observes target j
    weight: np.ndarray  # (steps, n_r) float32, attraction weight used in each step
    state: np.ndarray  # (steps, n_r) uint8, learning state index
    decisions: np.ndarray  # (n_decisions, N_DECISION_FIELDS + n_a) float64, see kernel_data.DECISION_FIELDS


def trace_layout(steps: int, n_r: int, n_t: int, n_a: int, learning: bool) -> dict[str, tuple[tuple, type]]:
    """Shape and dtype of each Trace array for ``steps`` recorded steps (the decision record at its
    worst-case capacity: one decision per robot per step)."""
    return {
        "robot_xy": ((steps, n_r, 2), np.float32),
        "target_xy": ((steps, n_t, 2), np.float32),
        "observed": ((steps, n_r, mask_words(n_t)), np.uint32),
        "weight": ((steps, n_r), np.float32),
        "state": ((steps, n_r), np.uint8),
        "decisions": ((steps * n_r if learning else 0, N_DECISION_FIELDS + n_a), np.float64),
    }


def new_trace(steps: int, n_r: int, n_t: int, n_a: int, learning: bool) -> Trace:
    """Empty Trace arrays to record ``steps`` steps (np.empty does not touch its pages, so the worst-case
    decision capacity costs nothing until used)."""
    return Trace(
        **{
            name: np.empty(shape, dtype)
            for name, (shape, dtype) in trace_layout(steps, n_r, n_t, n_a, learning).items()
        }
    )


CHUNK_BODY_STEPS = 150_000
"""work per kernel call, in bodies x steps (sensing is linear in the bodies): about 10 ms, so that Ctrl-C and SIGTERM, which
Python handles only between calls into compiled code, stop an episode within a fraction of a second"""


def chunk_steps(n_robots: int, n_targets: int) -> int:
    """Steps per kernel call (the result does not depend on it: the loop carries its state across)."""
    return max(1, CHUNK_BODY_STEPS // (n_robots + n_targets))


def new_world(scene: Scene, streams: Streams, speed: np.ndarray) -> World:
    """The kernel's bodies from an initial scene (the scene's arrays are moved in, not copied)."""
    return World(
        speed=np.asarray(speed, dtype=np.float64),
        robot_xy=scene.robot_xy,
        wander_heading=scene.wander_heading,
        velocity=np.zeros_like(scene.robot_xy),
        body_heading=scene.wander_heading.copy(),  # a unicycle body (M1) starts facing where it wanders
        target_xy=scene.target_xy,
        target_heading=scene.target_heading,
        target_goal=scene.target_goal,
        target_dwell=np.zeros(scene.target_xy.shape[0], dtype=np.int64),
        exhibits=scene.exhibits,
        rng_targets=stream_state(streams.targets),
        rng_wander=stream_state(streams.wander),
    )


def onset_targets(p: KernelParams, n_targets: int) -> int:
    """Width of the onset table (``Memory.onset``, n_r x width): the targets under first-arrival credit
    (M3), which alone reads it; 0 otherwise."""
    return n_targets if p.credit_first else 0


def new_memory(
    n_r: int, n_s: int, weights_of_action: np.ndarray, q_init: float, decisions: np.ndarray, rng_explore, *,
    n_targets: int, speed_factor: np.ndarray,
) -> Memory:  # fmt: skip
    """Every controller's memory before step 0 (weights 1, Q tables at q_init, nothing frozen, no target
    observed yet); ``n_targets`` is the width of the onset table (the targets under first-arrival credit,
    M3; 0 otherwise: it is n_r x n_t), ``speed_factor`` (n_r,) each robot's own."""
    n_a = weights_of_action.shape[0]
    return Memory(
        weight=np.ones(n_r),
        was_conflict=np.zeros(n_r, dtype=np.bool_),
        action_weights=np.asarray(weights_of_action, dtype=np.float64),
        q=np.full((n_r, n_s, n_a), float(q_init)),
        frozen=np.zeros((n_r, n_s), dtype=np.bool_),
        freeze_step=np.full((n_r, n_s), -1, dtype=np.int64),
        visits=np.zeros((n_r, n_s), dtype=np.int64),
        updates=np.zeros((n_r, n_s, n_a), dtype=np.int64),
        cur_state=np.zeros(n_r, dtype=np.int64),
        cur_action=np.zeros(n_r, dtype=np.int64),
        last_decision=np.zeros(n_r, dtype=np.int64),
        reward_acc=np.zeros((n_r, 3)),
        onset=np.full((n_r, n_targets), -1, dtype=np.int64),
        speed_factor=np.asarray(speed_factor, dtype=np.float64),
        decisions=decisions,
        n_decisions=np.zeros(1, dtype=np.int64),
        rng_explore=stream_state(rng_explore),
    )


def record_of(trace: Trace) -> Record:
    """The kernel's view of a trace's per-step arrays."""
    return Record(trace.robot_xy, trace.target_xy, trace.observed, trace.weight, trace.state)


def simulate(
    p: KernelParams, steps: int, world: World, memory: Memory, sums: np.ndarray, trace: Trace
) -> None:
    """Run the compiled loop over ``steps`` steps in chunks (arrays updated in place)."""
    from museum.model.kernel import run_steps  # numba loads here, not where jobs are only planned or checked

    n_r, n_t = world.robot_xy.shape[0], world.target_xy.shape[0]
    sensing = new_sensing(n_r, n_t)
    state = np.zeros(n_r, dtype=np.int64)
    rec = record_of(trace)
    chunk = chunk_steps(n_r, n_t)
    for t_start in range(0, steps, chunk):
        sensing = run_steps(p, t_start, min(t_start + chunk, steps), world, sensing, memory, state, sums, rec)


@dataclass
class EpisodeResult:
    """Metrics and learning outcome of one episode (and its trace when recorded)."""

    episode: int
    seed: int
    metrics: dict[str, float]
    q: np.ndarray  # (n_r, n_s, n_a) final Q tables
    frozen: np.ndarray  # (n_r, n_s) bool
    freeze_step: np.ndarray  # (n_r, n_s) int64, -1 = never frozen
    visits: np.ndarray  # (n_r, n_s) decisions taken in each state
    updates: np.ndarray  # (n_r, n_s, n_a) Q updates of each state-action
    learned: dict[str, float] = field(default_factory=dict)
    trace: Trace | None = None
    seconds: float = 0.0


def memory_estimate(cfg: Config, record: bool) -> int:
    """Bytes one episode of ``cfg`` holds at its peak: the kernel's sensing lists, the learning tables,
    and when recording the full-rate trace, its worst-case decision record and the writer's copy."""
    s = cfg.scenario
    n_r, n_t, steps = s.n_robots, s.n_targets, cfg.steps
    n_a = len(cfg.learn.weights) if isinstance(cfg.mode, LearnMode) else 1
    n_s = states.n_states(cfg.learn.max_targets_state, cfg.learn.max_robots_state)
    onsets = 8 * n_r * onset_targets(kernel_params(cfg), n_t)
    sensing = sum(
        int(np.prod(shape)) * np.dtype(dtype).itemsize for shape, dtype in sensing_layout(n_r, n_t).values()
    )
    kernel = sensing + onsets + 200 * n_r
    tables = n_r * n_s * (17 + 16 * n_a)  # q and updates per action; frozen, freeze_step, visits per state
    if not record:
        return kernel + tables
    nbytes = {
        name: int(np.prod(shape)) * np.dtype(dtype).itemsize
        for name, (shape, dtype) in trace_layout(
            steps, n_r, n_t, n_a, isinstance(cfg.mode, LearnMode)
        ).items()
    }
    decisions = nbytes.pop("decisions")
    if isinstance(cfg.mode, PolicyMode):  # one decision row per robot per decision, built in Python
        decisions = -(-steps // cfg.policy.decision_steps) * n_r * (N_DECISION_FIELDS + VELOCITY_COLUMNS) * 8
    return kernel + tables + 2 * sum(nbytes.values()) + decisions  # the writer holds a copy of the trace


def run_episode(cfg: Config, episode: int, record: bool = False) -> EpisodeResult:
    """Simulate episode ``episode`` of ``cfg`` (``cfg.steps`` steps) on the compiled kernel; ``record`` keeps
    the full-rate trace. An outside policy (mode=policy) is not the model's: ``museum.jobs.job.simulate``
    runs every mode."""
    if isinstance(cfg.mode, PolicyMode):
        raise ValueError("mode=policy runs through the environment: museum.jobs.job.simulate runs every mode")
    start = time.perf_counter()
    streams = episode_streams(cfg.seed, episode)
    scene = initial_scene(cfg, streams)
    s = cfg.scenario
    n_r, n_t, steps = s.n_robots, s.n_targets, cfg.steps
    weights_of_action = action_weights(cfg)
    n_a = weights_of_action.shape[0]
    p = kernel_params(cfg)
    n_s = states.n_states(p.max_targets_state, p.max_robots_state)
    learning = isinstance(cfg.mode, LearnMode)
    trace = new_trace(steps if record else 0, n_r, n_t, n_a, learning)
    factors = np.asarray(speed_factors(cfg), dtype=np.float64)
    world = new_world(scene, streams, factors * s.robot_speed)
    q_init = cfg.learn.q_init if learning else 0.0
    memory = new_memory(n_r, n_s, weights_of_action, q_init, trace.decisions, streams.explore,
                        n_targets=onset_targets(p, n_t),
                        speed_factor=factors)  # fmt: skip
    sums = np.zeros(N_SUMS)
    simulate(p, steps, world, memory, sums, trace)
    trace.decisions = trace.decisions[: memory.n_decisions[0]].copy()
    q, frozen, visits = memory.q, memory.frozen, memory.visits
    result = EpisodeResult(
        episode=episode,
        seed=cfg.seed,
        metrics=metrics_from_sums(sums, steps),
        q=q,
        frozen=frozen,
        freeze_step=memory.freeze_step,
        visits=visits,
        updates=memory.updates,
        trace=trace if record else None,
    )
    if learning and n_r >= 2:
        s11 = state_index(cfg, 1, 1)
        greedy = q[:, s11, :].argmax(axis=1)
        result.learned = learned_weight_summary(greedy, weights_of_action)
        result.learned["visited_11"] = int((visits[:, s11] > 0).all())
        result.learned["frozen_11"] = int(frozen[:, s11].sum())
        for i in range(n_r):  # each robot's greedy action in (1,1): who ended up the tracker, who the leaver
            result.learned[f"action11_r{i}"] = int(greedy[i])
    result.seconds = time.perf_counter() - start
    return result


def episode_row(cfg: Config, result: EpisodeResult, ident: dict | None = None) -> dict:
    """One tidy row: every field of the configuration as a flat column (``museum.config.config_columns``
    of ``ident``, the config's identity, computed here when not given), the episode and its metrics, and
    the learning outcome."""
    row = {
        **config_columns(identity(cfg) if ident is None else ident),
        "episode": result.episode,
        "seed": result.seed,
        "code": code_version(),
        **{k: result.metrics[k] for k in METRIC_NAMES},
    }
    row.update(result.learned)
    row["seconds"] = result.seconds
    return row
