"""Structured configs (the schema of every Hydra config group) and their validation.

Every number of the model lives here as a default, so any of them can be changed from the command
line. The YAML files in ``conf/`` only pick values; these dataclasses say what is allowed: each numeric
field declares its range once (``num``), its docstring states it, and ``validate`` -- called by
``Config(...)``, ``from_dict`` (Hydra) and ``run_job`` alike -- checks every field against it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import MISSING

from museum.model.states import n_states as count_states

TARGET_MOTIONS = ("random_walk", "evasive", "waypoints", "straight")
"""target motion models (docs/spec.md "Targets"); the config group ``targets`` has one file each"""
ACTION_TYPES = ("discrete", "velocity")
"""what an outside agent chooses (museum.env, mode=policy): an index into learn.weights, or a velocity"""
OBSERVATION_TYPES = ("paper", "local")
"""what an outside agent sees: the learner's discrete state, or the offsets of what it senses"""
ACTION_NAMES = ("small", "mid", "large")
"""names of the learning actions, by index into learn.weights (more weights: a3, a4, ...)"""


def action_name(action: int) -> str:
    """'small', 'mid', 'large', then 'a3', 'a4', ... for more weights."""
    return ACTION_NAMES[action] if action < len(ACTION_NAMES) else f"a{action}"


CONF_DIR = Path(__file__).parent / "conf"
"""the YAML config tree that ``python -m museum.run`` composes: in a checkout ``museum/conf`` links to the
top-level ``conf/`` (the one source of configs); a wheel carries the files there as package data"""

BIG = 1e9
"""the largest magnitude any model quantity may take: larger values are typos, and would overflow
log timestamps (steps x dt in ns) or the float32 positions of the logs"""
MAX_STATES = 256
"""the logs store the learning state index of each robot as uint8"""


class ConfigError(ValueError):
    """A user's configuration is invalid; the message names the value and what is allowed."""


@dataclass(frozen=True)
class Range:
    """The allowed values of a numeric field: finite, ``low`` to ``high``, either end open or closed."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def interval(self) -> str:
        """'[1, 32]', '(0, 1]', '[0, 1e9]' -- as each field's docstring states it."""
        return f"{'(' if self.low_open else '['}{_fmt(self.low)}, {_fmt(self.high)}{')' if self.high_open else ']'}"

    def text(self) -> str:
        """'an integer in [1, 32]', 'a number in (0, 1]' ..."""
        return f"{'an integer' if self.integer else 'a number'} in {self.interval()}"

    def check(self, where: str, value: Any) -> None:
        """Raise ConfigError unless ``value`` is of the right kind, finite and in range."""
        ok_kind = isinstance(value, int) if self.integer else isinstance(value, int | float)
        if isinstance(value, bool) or not ok_kind:
            raise ConfigError(f"{where}={value!r} is not {'an integer' if self.integer else 'a number'}; "
                              f"{where} must be {self.text()}.")  # fmt: skip
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where}={value!r} is not finite; {where} must be {self.text()}.")
        too_low = value <= self.low if self.low_open else value < self.low
        too_high = value >= self.high if self.high_open else value > self.high
        if too_low or too_high:
            raise ConfigError(f"{where}={value!r} is out of range; {where} must be {self.text()}.")


def _fmt(x: float) -> str:
    """A bound as people write it: 32, 0.5, 1e5, 1e9, 2**128."""
    if x == 2**128 - 1:
        return "2**128 - 1"
    if abs(x) >= 1e5:
        mantissa, exponent = f"{x:e}".split("e")
        return f"{'-' if x < 0 else ''}{float(mantissa.lstrip('-')):g}e{int(exponent)}"
    return f"{x:g}"


def num(default: Any = MISSING, *, factory: Any = None, **bounds: Any) -> Any:
    """A numeric dataclass field with its range: ``num(4.0, gt=0, le=1e5)``; lists check each item."""
    low_open, high_open = "gt" in bounds, "lt" in bounds
    rng = Range(
        low=bounds.get("gt", bounds.get("ge", -BIG)),
        high=bounds.get("lt", bounds.get("le", BIG)),
        low_open=low_open,
        high_open=high_open,
        integer=bool(bounds.get("integer", False)),
    )
    if factory is not None:
        return field(default_factory=factory, metadata={"range": rng})
    return field(default=default, metadata={"range": rng})


def choice(default: str, options: tuple[str, ...]) -> Any:
    """A string field that takes one of ``options``."""
    return field(default=default, metadata={"choices": options})


FREEZE_RULES = ("mean", "updated", "second")


@dataclass
class ScenarioConfig:
    name: str = "simplest"
    """label of the scenario (simplest: 4 m, 1 target, 2 robots; extended: 6 m, 3 targets)"""
    arena: float = num(4.0, gt=0, le=1e5)
    """side of the square walled arena, m; in (0, 1e5]"""
    n_robots: int = num(2, ge=1, le=10**6, integer=True)
    """team size; an integer in [1, 1e6] (memory is checked before a run)"""
    n_targets: int = num(1, ge=1, le=10**6, integer=True)
    """number of moving targets; an integer in [1, 1e6] (memory is checked before a run)"""
    sense_radius: float = num(1.0, gt=0, le=1e5)
    """a robot detects (observes, i.e. tracks) targets closer than this, m; in (0, 1e5]"""
    robot_sense_radius: float | None = num(1.5, gt=0, le=1e5)
    """a robot detects other robots closer than this, m; None = sense_radius (docs/model.md: why 1.5);
    in (0, 1e5]"""
    robot_speed: float = num(0.2, gt=0, le=1e3)
    """v_max of a robot with speed factor 1, m/s; in (0, 1000]"""
    body_diameter: float = num(0.1, gt=0, le=1e5)
    """diameter of every robot and target disc, m; in (0, 1e5], and less than the arena"""
    dt: float = num(0.1, gt=0, le=10)
    """simulation time step, s; in (0, 10]"""


def density_scenario(n_robots: int) -> ScenarioConfig:
    """The extended scenario's density at ``n_robots`` robots (12 on 6 m x 6 m): arena 6 sqrt(n / 12) m and
    n / 4 targets (``conf/scenario/large*.yaml``, ``museum.bench --scale``)."""
    return ScenarioConfig(name="extended_large", arena=6.0 * math.sqrt(n_robots / 12), n_robots=n_robots,
                          n_targets=max(1, n_robots // 4))  # fmt: skip


@dataclass
class TargetsConfig:
    motion: str = choice("random_walk", TARGET_MOTIONS)
    """target motion model: random_walk (constant speed, Gaussian heading noise, reflect off walls),
    evasive (away from robots within evade_radius, else random walk), waypoints (walk between exhibits,
    dwell at each), straight (constant velocity, reflect off walls)"""
    speed: float = num(0.1, ge=0, le=1e3)
    """target speed, m/s; in [0, 1000]"""
    heading_noise: float = num(0.1, ge=0, le=100)
    """standard deviation of the heading change per step, rad (random_walk, evasive); in [0, 100]"""
    evade_radius: float = num(1.0, gt=0, le=1e5)
    """evasive: a target senses robots closer than this, m; in (0, 1e5]"""
    evade_speed: float = num(0.15, ge=0, le=1e3)
    """evasive: top speed while fleeing, m/s, reached when the summed repulsion is >= 1; in [0, 1000]"""
    exhibits: int = num(6, ge=2, le=10**4, integer=True)
    """waypoints: number of exhibits, fixed points drawn at the start of each episode; an integer in [2, 10000]"""
    dwell: float = num(20.0, ge=0, le=1e6)
    """waypoints: mean dwell at an exhibit, s (uniform in [0, 2 dwell]); in [0, 1e6]"""


@dataclass
class TeamConfig:
    name: str = "homogeneous"
    """label of the team"""
    lead_speed_factor: float = num(1.0, gt=0, le=1e3)
    """speed factor of robot 0 (heterogeneous team: 1.3, i.e. 30% faster); the others have 1; in (0, 1000]"""
    speed_factors: list[float] | None = num(None, gt=0, le=1e3)
    """explicit speed factor per robot, each in (0, 1000]; overrides lead_speed_factor when given"""


@dataclass
class BehaviourConfig:
    full_speed_force: float = num(0.0, ge=0, le=BIG)
    """velocity = v_max * speed_factor * F / max(|F|, full_speed_force): 1 is SPEC's clamp (a weak
    force means a slow robot); 0 is full speed along F whatever its size (docs/model.md); in [0, 1e9]"""
    attract_repel_below: float = num(0.2, gt=0, le=1e5)
    """the target attraction profile repels closer than this, m; in (0, 1e5]"""
    attract_full_at: float = num(0.5, gt=0, le=1e5)
    """the target attraction reaches 1 at this distance and stays 1 to the sensing radius, m; in (0, 1e5]"""
    robot_repulsion_gain: float = num(1.0, ge=0, le=BIG)
    """robot repulsion magnitude at contact; falls linearly to 0 at the sensing radius; in [0, 1e9]"""
    wall_range: float = num(0.3, gt=0, le=1e5)
    """walls repel robots closer than this (centre to wall), m; in (0, 1e5]"""
    wall_gain: float = num(1.0, ge=0, le=BIG)
    """wall repulsion magnitude at the wall; falls linearly to 0 at wall_range; in [0, 1e9]"""
    wander_gain: float = num(1.0, ge=0, le=BIG)
    """magnitude of the wander force used when no target is detected; in [0, 1e9]"""
    wander_turn_noise: float = num(0.05, ge=0, le=100)
    """standard deviation of the wander heading change per step, rad; in [0, 100]"""
    max_accel: float = num(0.0, ge=0, le=BIG)
    """inertia (docs/model.md, mechanism M1): a robot is a unicycle whose forward speed changes by at most
    this per second, m/s^2; 0 = unbounded (SPEC: the velocity follows the force at once); in [0, 1e9]"""
    max_turn_rate: float = num(0.0, ge=0, le=BIG)
    """inertia (M1): the unicycle's heading turns by at most this per second, rad/s; 0 = unbounded;
    in [0, 1e9]"""
    contact_push: bool = False
    """body contact (M2): after each move, overlapping robot discs are pushed apart, each by a share of
    the overlap that falls with its own speed factor (the faster motor is stronger); off in SPEC"""
    contact_exponent: float = num(1.0, ge=0, le=100)
    """body contact (M2): robot i's share of an overlap with robot m is s_m^k / (s_i^k + s_m^k) for speed
    factors s; 0 = equal shares; in [0, 100]"""


@dataclass
class ApfMode:
    name: str = "apf"
    """pure potential field: attraction weight 1 always"""


@dataclass
class AdjustMode:
    name: str = "all"
    """'all' (every robot in conflict decreases) or 'selective' (only the farther robot decreases)"""
    ratio: float = num(0.8, gt=0, le=1)
    """weight decrease ratio (AWDR for all, SWDR for selective); in (0, 1]"""
    decay: str = choice("step", ("step", "event"))
    """'step': multiply every step while in conflict; 'event': once when a conflict starts"""
    floor: float = num(0.01, ge=0, le=1)
    """the weight never falls below this; in [0, 1]"""
    recovery: str = choice("reset", ("reset", "none"))
    """'reset': weight back to 1 when the conflict ends; 'none': keep the decreased weight"""


@dataclass
class LearnMode:
    name: str = "learn"
    """the paper's distributed learning controller (its parameters are in the top-level ``learn``)"""
    coordination: bool = True
    """freeze a state's policy once its best action stands out (the paper's coordination rule)"""


@dataclass
class PolicyMode:
    name: str = "policy"
    """an outside policy on the museum world (``museum.jobs.policy``), stepped through ``museum.env``; which one,
    and how it acts, is the top-level ``policy`` section (so a sweep over modes can set it)"""


@dataclass
class PolicyConfig:
    """The outside policy of mode=policy (``museum.jobs.policy``); no other mode reads it, nor has it in its
    identity."""

    factory: str = "museum.policies:constant"
    """``PKG.MODULE:FACTORY``, importable where the job runs: FACTORY(env) returns the policy, a callable
    from the agents' observations to their actions"""
    checkpoint: str | None = None
    """a file the factory loads (``FACTORY(env, checkpoint=PATH)``); its bytes are part of the run's
    identity (``policy.checkpoint_sha256``), its path is not; null: none"""
    action_type: str = choice("discrete", ACTION_TYPES)
    """'discrete': an index into learn.weights; 'velocity': a 2-D velocity in units of top speed"""
    observation_type: str = choice("paper", OBSERVATION_TYPES)
    """'paper': the learner's discrete state; 'local': offsets of the sensed targets and robots"""
    decision_steps: int = num(1, ge=1, le=10**9, integer=True)
    """simulation steps each action is held for; an integer in [1, 1e9]"""


@dataclass
class LearnConfig:
    """Parameters of the learning controller (used when mode=learn)."""

    weights: list[float] = num(factory=lambda: [0.1, 1.0, 3.0], ge=0, le=BIG)
    """attraction weight of each action: small, mid, large; 1 to 255 weights, each in [0, 1e9]"""
    alpha: float = num(0.3, gt=0, le=1)
    """learning rate (not in the paper; SPEC's 0.1 is model=literal, docs/model.md: why 0.3); in (0, 1]"""
    gamma: float = num(0.9, ge=0, lt=1)
    """discount per decision; in [0, 1)"""
    q_init: float = num(10.0, ge=-BIG, le=BIG)
    """initial value of every state-action pair; in [-1e9, 1e9]"""
    reselect_steps: int = num(100, ge=1, le=10**9, integer=True)
    """N: reselect the action when the state has not changed for this many steps; an integer in [1, 1e9]"""
    explore: float = num(1.0, ge=0, le=BIG)
    """half-width of the uniform exploration noise added to Q at selection (never stored); in [0, 1e9]"""
    freeze_margin: float = num(0.25, ge=0, le=BIG)
    """coordination: freeze when the best value exceeds the mean by this fraction of |mean|; in [0, 1e9]"""
    freeze_rule: str = choice("mean", FREEZE_RULES)
    """'mean': best vs mean of Q(s,.) (literal paper); 'updated': same, only when the updated action is
    the best; 'second': best vs the second best"""
    freeze_min_updates: int = num(10, ge=0, le=10**9, integer=True)
    """coordination: no freeze before every action of the state has been updated this many times
    ("when it feels it has learned enough"; 0 = SPEC's literal rule); an integer in [0, 1e9]"""
    freeze_tolerance: float = num(0.0, ge=0, le=BIG)
    """coordination: > 0 freezes only when the update just made moved its value by at most this (settled);
    in [0, 1e9]"""
    gamma_steps: int = num(0, ge=0, le=10**9, integer=True)
    """0: discount gamma per decision (literal); k > 0: gamma ** (interval steps / k) (semi-MDP);
    an integer in [0, 1e9]"""
    time_unit: float = num(100.0, gt=0, le=1e6)
    """time units per step in the time-based rewards TT, NR, WT ("0.005 * track target time"):
    1 = steps (SPEC), 0.1 = seconds, 100 = milliseconds (Webots' clock; docs/model.md); in (0, 1e6]"""
    reward_track: float = num(0.005, ge=-BIG, le=BIG)
    """TT per step tracking at least one target; in [-1e9, 1e9]"""
    reward_near_robot: float = num(-0.01, ge=-BIG, le=BIG)
    """NR per step with at least one robot detected; in [-1e9, 1e9]"""
    reward_sc_target: float = num(0.5, ge=-BIG, le=BIG)
    """SC per target gained at a state change; in [-1e9, 1e9]"""
    reward_sc_robot: float = num(2.0, ge=-BIG, le=BIG)
    """SC penalty per robot gained at a state change; in [-1e9, 1e9]"""
    reward_waste: float = num(-0.1, ge=-BIG, le=BIG)
    """WT per step tracking a target that a detected robot also tracks; in [-1e9, 1e9]"""
    tracking_credit: str = choice("every", ("every", "first"))
    """first arrival (mechanism M3): 'every' robot tracking a target earns TT (SPEC); 'first': of the robots
    observing a target, only those that began observing it first earn TT for it"""
    contest_delay: int = num(-1, ge=-1, le=10**9, integer=True)
    """first arrival (M3): a later robot that has observed the target for this many steps earns TT too;
    -1 = never, 0 = at once (the same as 'every'); an integer in [-1, 1e9]"""
    reselect_speed_exponent: float = num(0.0, ge=-100, le=100)
    """decision timing (mechanism M4): robot i reselects every max(1, round(N / s_i^k)) steps for its speed
    factor s_i; 0 = every robot every N steps (SPEC); in [-100, 100]"""
    max_targets_state: int = num(3, ge=1, le=MAX_STATES - 1, integer=True)
    """cap on the target count in the state; an integer in [1, 255], with at most 256 states in all"""
    max_robots_state: int = num(3, ge=1, le=MAX_STATES - 1, integer=True)
    """cap on the robot count in the state; an integer in [1, 255], with at most 256 states in all"""


@dataclass
class RecordConfig:
    format: str = choice("mcap", ("mcap", "mcap_rerun", "none"))
    """'mcap' (one MCAP log per episode), 'mcap_rerun' (also a native .rrd), 'none'"""
    pose_every: int = num(200, ge=1, le=10**9, integer=True)
    """steps between foxglove.PosesInFrame messages (the full-rate truth is in /world/state); each
    message costs about as much as 10 steps of simulation in the Python MCAP writer; an integer in [1, 1e9]"""
    block_steps: int = num(1000, ge=1, le=10**7, integer=True)
    """steps per /world/state message; an integer in [1, 1e7]"""
    state: bool = True
    """write the full-rate /world/state (positions, observations, weights and states at every step); false
    (``record=events``): the summary, events and poses only, 3-12% of the bytes, and everything the
    report, the catalog and the claims read; replay then says to rerun the episode (same seed, same bytes)"""


@dataclass
class TrackingConfig:
    name: str = choice("none", ("none", "mlflow"))
    """'none', or 'mlflow': every job an MLflow run, nested under one parent run per sweep (museum.jobs.tracking;
    the extra ``pip install -e ".[mlflow]"``)"""
    uri: str = ""
    """the tracking URI; '' = an embedded store, sqlite:///<cwd>/outputs/mlflow.db (no server to start)"""
    experiment: str = "museum"
    """the MLflow experiment the runs go into"""
    log_episodes: bool = False
    """also copy each episode's MCAP log into the run's artifacts (else they are named by a tag)"""


@dataclass
class Config:
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    team: TeamConfig = field(default_factory=TeamConfig)
    targets: TargetsConfig = field(default_factory=TargetsConfig)
    behaviour: BehaviourConfig = field(default_factory=BehaviourConfig)
    mode: Any = MISSING
    """control mode: one of the schemas ApfMode, AdjustMode, LearnMode (config group ``mode``)"""
    learn: LearnConfig = field(default_factory=LearnConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    """the outside policy of mode=policy (``museum.jobs.policy``)"""
    record: RecordConfig = field(default_factory=RecordConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    episodes: int = num(30, ge=1, le=10**6, integer=True)
    """episodes per configuration; an integer in [1, 1e6]"""
    steps: int = num(20000, ge=1, le=10**12, integer=True)
    """steps per episode; an integer in [1, 1e12] (memory is checked before a run)"""
    seed: int = num(0, ge=0, le=2**128 - 1, integer=True)
    """episode k of every configuration depends only on (seed, k); an integer in [0, 2**128 - 1]"""
    workers: int = num(0, ge=0, le=4096, integer=True)
    """worker processes for the episodes of a job; 0 = one per core; an integer in [0, 4096]"""
    progress: bool = True
    """progress bar on a terminal (plain log lines otherwise)"""
    resume: bool = True
    """keep and skip episodes whose log is already complete and of this same configuration"""
    tag: str = ""
    """free label stored with every episode, e.g. which sensitivity variant a job is"""

    def __post_init__(self) -> None:
        # a Config built in Python is checked as strictly as one composed by Hydra
        if self.mode is not MISSING and not isinstance(self.mode, str):
            validate(self)


MODE_SCHEMAS: dict[str, type] = {
    "apf": ApfMode,
    "all": AdjustMode,
    "selective": AdjustMode,
    "learn": LearnMode,
    "policy": PolicyMode,
}
"""the schema of each control mode (a new controller: its schema here)"""
MODES = tuple(MODE_SCHEMAS)
"""every control mode a config may name"""
OUTSIDE_MODES = ("policy",)
"""the modes whose actions come from outside the compiled loop, through ``museum.env`` (``museum.jobs.policy``)"""
KERNEL_MODES = tuple(m for m in MODES if m not in OUTSIDE_MODES)
"""the modes whose controller the compiled kernel runs, in the order of their kernel codes
(museum.model.kernel_data.MODE_CODES)"""
HEURISTIC_MODES = tuple(m for m, schema in MODE_SCHEMAS.items() if schema is AdjustMode)
"""the weight-adjusting heuristics of the paper (all, selective): the modes with a ratio"""
SECTIONS: dict[str, type] = {
    "scenario": ScenarioConfig,
    "team": TeamConfig,
    "targets": TargetsConfig,
    "behaviour": BehaviourConfig,
    "learn": LearnConfig,
    "policy": PolicyConfig,
    "record": RecordConfig,
    "tracking": TrackingConfig,
}


def register_configs() -> None:
    """Register the schemas with Hydra's ConfigStore (called by the entry points, not at import)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    for schema in set(MODE_SCHEMAS.values()):  # ApfMode -> schema/mode/apf, used by conf/mode/*.yaml
        cs.store(group="schema/mode", name=schema.__name__.removesuffix("Mode").lower(), node=schema)
    cs.store(group="schema/scenario", name="base", node=ScenarioConfig)
    cs.store(group="schema/team", name="base", node=TeamConfig)
    cs.store(group="schema/targets", name="base", node=TargetsConfig)
    cs.store(group="schema/record", name="base", node=RecordConfig)
    cs.store(group="schema/tracking", name="base", node=TrackingConfig)
    from omegaconf import OmegaConf

    # a single run's dir is named by its overrides, as a sweep's job dirs are (conf/config.yaml)
    OmegaConf.register_new_resolver("museum_suffix", lambda text: f"_{text}" if text else "", replace=True)


def compose(overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """A validated Config from Hydra overrides (``["scenario=extended", "mode=apf"]``), composed from
    ``conf/`` as ``python -m museum.run`` does."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    register_configs()
    outer = GlobalHydra.instance().hydra  # inside a Hydra app or test: set aside, then put back
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
            cfg = hydra_compose("config", overrides=list(overrides))
    finally:
        GlobalHydra.instance().hydra = outer
    return from_dict(OmegaConf.to_container(cfg, resolve=True))


def _choice(where: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ConfigError(f"{where}={value!r} is not allowed; choose one of: {', '.join(allowed)}.")


def _check_keys(where: str, given: dict, schema: type) -> None:
    names = {f.name for f in dataclasses.fields(schema)}
    unknown = sorted(set(given) - names)
    if unknown:
        raise ConfigError(
            f"unknown config key {where + '.' if where else ''}{unknown[0]}; "
            f"{where or 'the top level'} allows: {', '.join(sorted(names))}."
        )


def _build(schema: type, given: Any, where: str) -> Any:
    if not isinstance(given, dict):
        raise ConfigError(f"{where}={given!r} is not a group of settings; give {where}.<field>=<value>.")
    _check_keys(where, given, schema)
    return schema(**given)


def from_dict(raw: dict) -> Config:
    """Build and validate a Config from a plain (resolved) dict, e.g. ``OmegaConf.to_container(cfg)``."""
    raw = {k: v for k, v in raw.items() if k not in ("experiment", "hydra")}
    _check_keys("", raw, Config)
    mode_raw = raw.get("mode") or {}
    if not isinstance(mode_raw, dict):
        raise ConfigError(f"mode={mode_raw!r} is not allowed; choose one of: {', '.join(MODES)}.")
    mode_name = mode_raw.get("name")
    _choice("mode", mode_name, MODES)
    sub = {name: _build(schema, raw.get(name) or {}, name) for name, schema in SECTIONS.items()}
    sub["mode"] = _build(MODE_SCHEMAS[mode_name], dict(mode_raw), "mode")
    top = {k: v for k, v in raw.items() if k not in sub}
    return Config(**sub, **top)  # Config.__post_init__ validates


def _sections(cfg: Config) -> list[tuple[str, Any]]:
    """(dotted prefix, dataclass) of the top level and of every section: what validate and identity walk."""
    return [("", cfg), *((name, getattr(cfg, name)) for name in (*SECTIONS, "mode"))]


def _check_fields(where: str, section: Any) -> None:
    """Every declared range and choice of one dataclass instance."""
    for f in dataclasses.fields(section):
        value = getattr(section, f.name)
        name = f"{where}.{f.name}" if where else f.name
        if "choices" in f.metadata:
            _choice(name, value, f.metadata["choices"])
        if f.type == "bool" and not isinstance(value, bool):
            raise ConfigError(f"{name}={value!r} is not allowed; {name} must be true or false.")
        rng = f.metadata.get("range")
        if rng is None or value is None:  # None only where the annotation allows it (checked by OmegaConf)
            continue
        if isinstance(value, list | tuple):
            for i, item in enumerate(value):
                rng.check(f"{name}[{i}]", item)
        else:
            rng.check(name, value)


def validate(cfg: Config) -> None:
    """Raise ConfigError naming the first bad value and what is allowed (the one place every way of
    building a config goes through: ``Config(...)``, ``from_dict``, ``run_job``)."""
    for name, schema in SECTIONS.items():
        if not isinstance(getattr(cfg, name), schema):
            raise ConfigError(f"{name} must be a {schema.__name__}, not {getattr(cfg, name)!r}.")
    m = cfg.mode
    if not isinstance(m, tuple(MODE_SCHEMAS.values())):
        raise ConfigError(f"mode={m!r} is not allowed; choose one of: {', '.join(MODES)}.")
    _choice("mode", m.name, tuple(name for name, schema in MODE_SCHEMAS.items() if schema is type(m)))
    for where, section in _sections(cfg):
        _check_fields(where, section)
    s = cfg.scenario
    free = (s.arena - s.body_diameter) ** 2
    if s.body_diameter >= s.arena or (s.n_robots + s.n_targets) * 2 * s.body_diameter**2 > free:
        raise ConfigError(
            f"scenario.arena={s.arena} is too small for {s.n_robots} robots and {s.n_targets} targets "
            f"of diameter {s.body_diameter}; use a larger arena or fewer bodies."
        )
    t = cfg.team
    if t.speed_factors is not None and len(t.speed_factors) != s.n_robots:
        raise ConfigError(
            f"team.speed_factors has {len(t.speed_factors)} entries; it needs one per robot "
            f"(scenario.n_robots={s.n_robots})."
        )
    b = cfg.behaviour
    if not s.body_diameter <= b.attract_repel_below < b.attract_full_at:
        raise ConfigError(
            f"behaviour.attract_repel_below={b.attract_repel_below} and attract_full_at={b.attract_full_at} "
            f"must satisfy body_diameter <= attract_repel_below < attract_full_at."
        )
    lc = cfg.learn
    if not 1 <= len(lc.weights) <= 255:
        raise ConfigError(f"learn.weights has {len(lc.weights)} entries; give 1 to 255 attraction weights.")
    n_states = count_states(lc.max_targets_state, lc.max_robots_state)
    if n_states > MAX_STATES:
        raise ConfigError(
            f"learn.max_targets_state={lc.max_targets_state} and learn.max_robots_state={lc.max_robots_state} "
            f"give {n_states} learning states; the logs store a state index in one byte, so "
            f"(max_targets_state + 1) * (max_robots_state + 1) must be at most {MAX_STATES}."
        )
    if isinstance(m, PolicyMode):
        _check_policy_fields(cfg.policy)
    if cfg.record.format != "none" and cfg.steps * s.dt * 1e9 >= 2**63:
        raise ConfigError(
            f"steps={cfg.steps} with scenario.dt={s.dt} is {cfg.steps * s.dt:.3g} s of simulated time, "
            "more than a log's nanosecond timestamps hold (292 years); use fewer steps or record=none."
        )


def _check_policy_fields(policy: PolicyConfig) -> None:
    """The policy's factory has the form PKG.MODULE:FACTORY, and its checkpoint, if any, is a file (whether
    the factory imports is ``museum.jobs.policy.load_factory``'s to say, where the job starts)."""
    import re

    factory = policy.factory
    if not isinstance(factory, str) or not re.fullmatch(r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*", factory):
        raise ConfigError(f"policy.factory={factory!r} is not allowed; give the policy's factory as "
                          "PKG.MODULE:FACTORY, e.g. policy.factory=museum.policies:constant.")  # fmt: skip
    if policy.checkpoint is not None and not Path(policy.checkpoint).is_file():
        raise ConfigError(f"policy.checkpoint={policy.checkpoint!r} is not a file; give the path of the file "
                          "the policy's factory loads, or leave it out (null).")  # fmt: skip


@functools.lru_cache(maxsize=64)
def _file_sha256(path: str, size: int, mtime_ns: int) -> str:
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def velocity_policy(cfg: Config) -> bool:
    """Whether ``cfg`` runs an outside policy that acts with velocities (mode=policy,
    policy.action_type=velocity), whose decision rows carry its (vx, vy) instead of a Q row."""
    return isinstance(cfg.mode, PolicyMode) and cfg.policy.action_type == "velocity"


def checkpoint_sha256(path: str) -> str:
    """The SHA-256 of a policy's checkpoint file (cached while its size and mtime stay)."""
    import os

    st = os.stat(path)
    return _file_sha256(os.path.abspath(path), st.st_size, st.st_mtime_ns)


def speed_factors(cfg: Config) -> list[float]:
    """Speed factor of each robot: explicit list, or robot 0 at lead_speed_factor and the rest at 1."""
    if cfg.team.speed_factors is not None:
        return [float(f) for f in cfg.team.speed_factors]
    return [float(cfg.team.lead_speed_factor)] + [1.0] * (cfg.scenario.n_robots - 1)


IDENTITY_EXCLUDES = ("episodes", "workers", "progress", "resume", "record.format", "record.state", "tracking.name",
                     "tracking.uri", "tracking.experiment", "tracking.log_episodes", "policy.checkpoint")  # fmt: skip
"""fields that do not change an episode's results: how many episodes a job runs, how it runs them, whether
its log also has a .rrd view or the full-rate state (a job may hold logs with and without), where it
is tracked, and where a policy's checkpoint lies (its bytes are in the identity instead)"""


def flatten(tree: dict, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``; lists stay values."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def identity(cfg: Config) -> dict[str, Any]:
    """Every field that fixes what episode k's log holds (the model, seed, steps, tag, log layout),
    flat and JSON-ready. Two configs give the same episode k exactly when their identities are equal."""
    flat = flatten(dataclasses.asdict(cfg))
    for where, section in _sections(cfg):
        for f in dataclasses.fields(section):
            rng = f.metadata.get("range")
            key = f"{where}.{f.name}" if where else f.name
            if rng is not None and not rng.integer and flat.get(key) is not None:  # 4 and 4.0: one value
                value = flat[key]
                flat[key] = [float(v) for v in value] if isinstance(value, list) else float(value)
    if not isinstance(cfg.mode, PolicyMode):
        # no other mode reads the policy section: its episodes are the same whatever the section says
        flat = {k: v for k, v in flat.items() if not k.startswith("policy.")}
    elif cfg.policy.checkpoint is not None:
        # what the policy is: the bytes of its checkpoint, not where it lies (a retrained file is another run)
        flat["policy.checkpoint_sha256"] = checkpoint_sha256(cfg.policy.checkpoint)
    return {k: v for k, v in sorted(flat.items()) if k not in IDENTITY_EXCLUDES}


WORLD_SECTIONS = ("scenario", "team", "targets", "behaviour")
"""the sections that fix the world an episode happens in (equal for two arms of a pair)"""
PARAMETER_SECTIONS = (*WORLD_SECTIONS, "learn")
"""the sections whose fields are a model's parameters (the report's sensitivity axes)"""


def column_name(key: str) -> str:
    """The episode-table column of a config key: a section's ``name`` is the section (``mode``, ``team``,
    ``scenario``); a field of ``targets`` is ``target_<field>`` (``target_speed``, ``target_motion``);
    any other field is its own name (``scenario.sense_radius`` -> ``sense_radius``)."""
    section, _, field_name = key.rpartition(".")
    if field_name == "name" and section:
        return section
    if section == "targets":
        return f"target_{field_name}"
    if section == "policy":
        return f"policy_{field_name}"
    return field_name


@functools.cache
def _dotted() -> dict[str, str]:
    out: dict[str, str] = {}
    for f in dataclasses.fields(Config):
        if f.name not in SECTIONS and f.name != "mode":
            out.setdefault(f.name, f.name)
    for where, schemas in (*((n, (c,)) for n, c in SECTIONS.items()), ("mode", tuple(MODE_SCHEMAS.values()))):
        for schema in schemas:
            for f in dataclasses.fields(schema):
                out.setdefault(column_name(f"{where}.{f.name}"), f"{where}.{f.name}")
    return out


def dotted_columns(columns) -> dict[str, str]:
    """The full dotted config name (``learn.alpha``, ``mode.name``, ``targets.motion``) of each episode-table
    column that is a config field: the names every file a user reads gives them (``episodes.csv``,
    ``summary.csv``, the run catalog); the analysis works on the short columns (``column_name``)."""
    names = _dotted()
    return {c: names[c] for c in columns if c in names and names[c] != c}


def config_columns(ident: dict[str, Any]) -> dict[str, Any]:
    """The identity of a configuration as flat episode-table columns (lists as JSON text, so that they
    group and compare); the one mapping from config to columns, as mesa's batch runner does."""
    import json

    return {column_name(k): json.dumps(v) if isinstance(v, list) else v for k, v in ident.items()}


def section_columns(sections: tuple[str, ...]) -> tuple[str, ...]:
    """The columns of every field of the given sections (``mode``: of every mode schema)."""
    out: list[str] = []
    for where in sections:
        schemas = set(MODE_SCHEMAS.values()) if where == "mode" else {SECTIONS[where]}
        for schema in sorted(schemas, key=lambda c: c.__name__):
            for f in dataclasses.fields(schema):
                column = column_name(f"{where}.{f.name}")
                if column not in out:
                    out.append(column)
    return tuple(out)


def identity_hash(ident: dict[str, Any]) -> str:
    """A short stable hash of an identity (stored in each log; equal hashes = same configuration)."""
    import hashlib
    import json

    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]


def identity_diff(old: dict[str, Any], new: dict[str, Any], limit: int = 6) -> str:
    """'learn.alpha 0.3 -> 0.9, scenario.sense_radius 1.0 -> 1.4' (fields that differ, first ``limit``)."""
    names = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
    parts = [f"{k} {old.get(k, '(absent)')!r} -> {new.get(k, '(absent)')!r}" for k in names[:limit]]
    more = f" and {len(names) - limit} more" if len(names) > limit else ""
    return ", ".join(parts) + more
