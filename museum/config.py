"""Structured configs (the schema of every Hydra config group) and their validation.

Every number of the model lives here as a default, so any of them can be changed from the command
line. The YAML files in ``conf/`` only pick values; these dataclasses say what is allowed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import MISSING

MODES = ("apf", "all", "selective", "learn")
CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
"""the YAML config tree that ``python -m museum.run`` composes (an editable install keeps it beside the package)"""


class ConfigError(ValueError):
    """A user's configuration is invalid; the message names the value and what is allowed."""


@dataclass
class ScenarioConfig:
    name: str = "simplest"
    """label of the scenario (simplest: 4 m, 1 target, 2 robots; extended: 6 m, 3 targets)"""
    arena: float = 4.0
    """side of the square walled arena, m"""
    n_robots: int = 2
    """team size"""
    n_targets: int = 1
    """number of moving targets"""
    sense_radius: float = 1.0
    """a robot detects (observes, i.e. tracks) targets closer than this, m"""
    robot_sense_radius: float | None = 1.5
    """a robot detects other robots closer than this, m; None = sense_radius (docs/model.md: why 1.5)"""
    robot_speed: float = 0.2
    """v_max of a robot with speed factor 1, m/s"""
    body_diameter: float = 0.1
    """diameter of every robot and target disc, m"""
    dt: float = 0.1
    """simulation time step, s"""


@dataclass
class TargetsConfig:
    motion: str = "random_walk"
    """target motion model: random_walk (constant speed, Gaussian heading noise, reflect off walls)"""
    speed: float = 0.1
    """target speed, m/s"""
    heading_noise: float = 0.1
    """standard deviation of the heading change per step, rad"""


@dataclass
class TeamConfig:
    name: str = "homogeneous"
    """label of the team"""
    lead_speed_factor: float = 1.0
    """speed factor of robot 0 (heterogeneous team: 1.3, i.e. 30% faster); the others have 1"""
    speed_factors: list[float] | None = None
    """explicit speed factor per robot; overrides lead_speed_factor when given"""


@dataclass
class BehaviourConfig:
    full_speed_force: float = 0.0
    """velocity = v_max * speed_factor * F / max(|F|, full_speed_force): 1 is SPEC's clamp (a weak
    force means a slow robot); 0 is full speed along F whatever its size (docs/model.md)"""
    attract_repel_below: float = 0.2
    """the target attraction profile repels closer than this, m"""
    attract_full_at: float = 0.5
    """the target attraction reaches 1 at this distance and stays 1 to the sensing radius, m"""
    robot_repulsion_gain: float = 1.0
    """robot repulsion magnitude at contact; falls linearly to 0 at the sensing radius"""
    wall_range: float = 0.3
    """walls repel robots closer than this (centre to wall), m"""
    wall_gain: float = 1.0
    """wall repulsion magnitude at the wall; falls linearly to 0 at wall_range"""
    wander_gain: float = 1.0
    """magnitude of the wander force used when no target is detected"""
    wander_turn_noise: float = 0.05
    """standard deviation of the wander heading change per step, rad"""


@dataclass
class ApfMode:
    name: str = "apf"
    """pure potential field: attraction weight 1 always"""


@dataclass
class AdjustMode:
    name: str = "all"
    """'all' (every robot in conflict decreases) or 'selective' (only the farther robot decreases)"""
    ratio: float = 0.8
    """weight decrease ratio (AWDR for all, SWDR for selective), in (0, 1]"""
    decay: str = "step"
    """'step': multiply every step while in conflict; 'event': once when a conflict starts"""
    floor: float = 0.01
    """the weight never falls below this"""
    recovery: str = "reset"
    """'reset': weight back to 1 when the conflict ends; 'none': keep the decreased weight"""


@dataclass
class LearnMode:
    name: str = "learn"
    """the paper's distributed learning controller (its parameters are in the top-level ``learn``)"""
    coordination: bool = True
    """freeze a state's policy once its best action stands out (the paper's coordination rule)"""


@dataclass
class LearnConfig:
    """Parameters of the learning controller (used when mode=learn)."""

    weights: list[float] = field(default_factory=lambda: [0.1, 1.0, 3.0])
    """attraction weight of each action: small, mid, large"""
    alpha: float = 0.3
    """learning rate (not in the paper; SPEC's 0.1 is model=literal, docs/model.md: why 0.3)"""
    gamma: float = 0.9
    """discount per decision"""
    q_init: float = 10.0
    """initial value of every state-action pair"""
    reselect_steps: int = 100
    """N: reselect the action when the state has not changed for this many steps"""
    explore: float = 1.0
    """half-width of the uniform exploration noise added to Q at selection (never stored)"""
    freeze_margin: float = 0.25
    """coordination: freeze when the best value exceeds the mean by this fraction of |mean|"""
    freeze_rule: str = "mean"
    """'mean': best vs mean of Q(s,.) (literal paper); 'updated': same, only when the updated action is
    the best; 'second': best vs the second best"""
    freeze_min_updates: int = 10
    """coordination: no freeze before every action of the state has been updated this many times
    ("when it feels it has learned enough"; 0 = SPEC's literal rule)"""
    freeze_tolerance: float = 0.0
    """coordination: > 0 freezes only when the update just made moved its value by at most this (settled)"""
    gamma_steps: int = 0
    """0: discount gamma per decision (literal); k > 0: gamma ** (interval steps / k) (semi-MDP)"""
    time_unit: float = 100.0
    """time units per step in the time-based rewards TT, NR, WT ("0.005 * track target time"):
    1 = steps (SPEC), 0.1 = seconds, 100 = milliseconds (Webots' clock; docs/model.md)"""
    reward_track: float = 0.005
    """TT per step tracking at least one target"""
    reward_near_robot: float = -0.01
    """NR per step with at least one robot detected"""
    reward_sc_target: float = 0.5
    """SC per target gained at a state change"""
    reward_sc_robot: float = 2.0
    """SC penalty per robot gained at a state change"""
    reward_waste: float = -0.1
    """WT per step tracking a target that a detected robot also tracks"""
    max_targets_state: int = 3
    """cap on the target count in the state"""
    max_robots_state: int = 3
    """cap on the robot count in the state"""


@dataclass
class RecordConfig:
    format: str = "mcap"
    """'mcap' (one MCAP log per episode), 'mcap_rerun' (also a native .rrd), 'none'"""
    pose_every: int = 200
    """steps between foxglove.PosesInFrame messages (the full-rate truth is in /world/state); each
    message costs about as much as 10 steps of simulation in the Python MCAP writer"""
    block_steps: int = 1000
    """steps per /world/state message"""


@dataclass
class Config:
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    team: TeamConfig = field(default_factory=TeamConfig)
    targets: TargetsConfig = field(default_factory=TargetsConfig)
    behaviour: BehaviourConfig = field(default_factory=BehaviourConfig)
    mode: Any = MISSING
    """control mode: one of the schemas ApfMode, AdjustMode, LearnMode (config group ``mode``)"""
    learn: LearnConfig = field(default_factory=LearnConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
    episodes: int = 30
    """episodes per configuration"""
    steps: int = 20000
    """steps per episode"""
    seed: int = 0
    """episode k of every configuration depends only on (seed, k)"""
    workers: int = 0
    """worker processes for the episodes of a job; 0 = one per core"""
    progress: bool = True
    """progress bar on a terminal (plain log lines otherwise)"""
    resume: bool = True
    """keep and skip episodes whose log is already complete in the job dir"""
    tag: str = ""
    """free label stored with every episode, e.g. which sensitivity variant a job is"""


MODE_SCHEMAS: dict[str, type] = {
    "apf": ApfMode,
    "all": AdjustMode,
    "selective": AdjustMode,
    "learn": LearnMode,
}


def register_configs() -> None:
    """Register the schemas with Hydra's ConfigStore (called by the entry points, not at import)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    cs.store(group="schema/mode", name="apf", node=ApfMode)
    cs.store(group="schema/mode", name="adjust", node=AdjustMode)
    cs.store(group="schema/mode", name="learn", node=LearnMode)
    cs.store(group="schema/scenario", name="base", node=ScenarioConfig)
    cs.store(group="schema/team", name="base", node=TeamConfig)
    cs.store(group="schema/targets", name="base", node=TargetsConfig)
    cs.store(group="schema/record", name="base", node=RecordConfig)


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


def _build(schema: type, given: dict, where: str) -> Any:
    _check_keys(where, given, schema)
    return schema(**given)


def from_dict(raw: dict) -> Config:
    """Build and validate a Config from a plain (resolved) dict, e.g. ``OmegaConf.to_container(cfg)``."""
    raw = {k: v for k, v in raw.items() if k not in ("experiment", "hydra")}
    _check_keys("", raw, Config)
    mode_raw = dict(raw.get("mode") or {})
    mode_name = mode_raw.get("name")
    _choice("mode", mode_name, MODES)
    sub = {
        "scenario": _build(ScenarioConfig, dict(raw.get("scenario") or {}), "scenario"),
        "team": _build(TeamConfig, dict(raw.get("team") or {}), "team"),
        "targets": _build(TargetsConfig, dict(raw.get("targets") or {}), "targets"),
        "behaviour": _build(BehaviourConfig, dict(raw.get("behaviour") or {}), "behaviour"),
        "mode": _build(MODE_SCHEMAS[mode_name], mode_raw, "mode"),
        "learn": _build(LearnConfig, dict(raw.get("learn") or {}), "learn"),
        "record": _build(RecordConfig, dict(raw.get("record") or {}), "record"),
    }
    top = {k: v for k, v in raw.items() if k not in sub}
    cfg = Config(**sub, **top)
    validate(cfg)
    return cfg


def _int(where: str, value: Any, low: int, what: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where}={value!r} is not an integer; {where} must be {what}.")
    if value < low:
        raise ConfigError(f"{where}={value!r} is out of range; {where} must be {what}.")


def _pos(where: str, value: Any, zero_ok: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}={value!r} is not a number; {where} must be a positive number.")
    if value < 0 or (value == 0 and not zero_ok):
        raise ConfigError(
            f"{where}={value!r} is out of range; {where} must be {'>= 0' if zero_ok else '> 0'}."
        )


def validate(cfg: Config) -> None:
    """Raise ConfigError naming the first bad value and what is allowed."""
    _int("episodes", cfg.episodes, 1, "a whole number >= 1")
    _int("steps", cfg.steps, 1, "a whole number >= 1")
    _int("seed", cfg.seed, 0, "a whole number >= 0")
    _int("workers", cfg.workers, 0, "a whole number >= 0 (0 = one per core)")
    s = cfg.scenario
    _int("scenario.n_robots", s.n_robots, 1, "a whole number >= 1")
    _int("scenario.n_targets", s.n_targets, 1, "a whole number between 1 and 32")
    if s.n_targets > 32:
        raise ConfigError(f"scenario.n_targets={s.n_targets} is out of range; it must be between 1 and 32.")
    for name in ("arena", "sense_radius", "robot_speed", "body_diameter", "dt"):
        _pos(f"scenario.{name}", getattr(s, name))
    if s.robot_sense_radius is not None:
        _pos("scenario.robot_sense_radius", s.robot_sense_radius)
    free = (s.arena - s.body_diameter) ** 2
    if s.body_diameter >= s.arena or (s.n_robots + s.n_targets) * 2 * s.body_diameter**2 > free:
        raise ConfigError(
            f"scenario.arena={s.arena} is too small for {s.n_robots} robots and {s.n_targets} targets "
            f"of diameter {s.body_diameter}; use a larger arena or fewer bodies."
        )
    _choice("targets.motion", cfg.targets.motion, ("random_walk",))
    _pos("targets.speed", cfg.targets.speed, zero_ok=True)
    _pos("targets.heading_noise", cfg.targets.heading_noise, zero_ok=True)
    t = cfg.team
    _pos("team.lead_speed_factor", t.lead_speed_factor)
    if t.speed_factors is not None:
        if len(t.speed_factors) != s.n_robots:
            raise ConfigError(
                f"team.speed_factors has {len(t.speed_factors)} entries; it needs one per robot "
                f"(scenario.n_robots={s.n_robots})."
            )
        for i, f in enumerate(t.speed_factors):
            _pos(f"team.speed_factors[{i}]", f)
    b = cfg.behaviour
    _pos("behaviour.full_speed_force", b.full_speed_force, zero_ok=True)
    for name in ("attract_repel_below", "attract_full_at", "wall_range"):
        _pos(f"behaviour.{name}", getattr(b, name))
    for name in ("robot_repulsion_gain", "wall_gain", "wander_gain", "wander_turn_noise"):
        _pos(f"behaviour.{name}", getattr(b, name), zero_ok=True)
    if not s.body_diameter <= b.attract_repel_below < b.attract_full_at:
        raise ConfigError(
            f"behaviour.attract_repel_below={b.attract_repel_below} and attract_full_at={b.attract_full_at} "
            f"must satisfy body_diameter <= attract_repel_below < attract_full_at."
        )
    m = cfg.mode
    if isinstance(m, AdjustMode):
        _choice("mode", m.name, ("all", "selective"))
        if isinstance(m.ratio, bool) or not isinstance(m.ratio, int | float) or not 0 < m.ratio <= 1:
            raise ConfigError(f"mode.ratio={m.ratio!r} is out of range; it must be in (0, 1].")
        _choice("mode.decay", m.decay, ("step", "event"))
        _choice("mode.recovery", m.recovery, ("reset", "none"))
        if not 0 <= m.floor <= 1:
            raise ConfigError(f"mode.floor={m.floor!r} is out of range; it must be in [0, 1].")
    lc = cfg.learn
    if len(lc.weights) < 1:
        raise ConfigError("learn.weights is empty; give at least one attraction weight.")
    for i, w in enumerate(lc.weights):
        _pos(f"learn.weights[{i}]", w, zero_ok=True)
    if not 0 < lc.alpha <= 1:
        raise ConfigError(f"learn.alpha={lc.alpha!r} is out of range; it must be in (0, 1].")
    if not 0 <= lc.gamma < 1:
        raise ConfigError(f"learn.gamma={lc.gamma!r} is out of range; it must be in [0, 1).")
    _int("learn.reselect_steps", lc.reselect_steps, 1, "a whole number >= 1")
    _int("learn.max_targets_state", lc.max_targets_state, 1, "a whole number >= 1")
    _int("learn.max_robots_state", lc.max_robots_state, 1, "a whole number >= 1")
    _pos("learn.explore", lc.explore, zero_ok=True)
    _pos("learn.time_unit", lc.time_unit)
    _pos("learn.freeze_margin", lc.freeze_margin, zero_ok=True)
    _choice("learn.freeze_rule", lc.freeze_rule, FREEZE_RULES)
    _int("learn.freeze_min_updates", lc.freeze_min_updates, 0, "a whole number >= 0")
    _pos("learn.freeze_tolerance", lc.freeze_tolerance, zero_ok=True)
    _int("learn.gamma_steps", lc.gamma_steps, 0, "a whole number >= 0 (0 = per decision)")
    r = cfg.record
    _choice("record.format", r.format, ("mcap", "mcap_rerun", "none"))
    _int("record.pose_every", r.pose_every, 1, "a whole number >= 1")
    _int("record.block_steps", r.block_steps, 1, "a whole number >= 1")


FREEZE_RULES = ("mean", "updated", "second")


def speed_factors(cfg: Config) -> list[float]:
    """Speed factor of each robot: explicit list, or robot 0 at lead_speed_factor and the rest at 1."""
    if cfg.team.speed_factors is not None:
        return [float(f) for f in cfg.team.speed_factors]
    return [float(cfg.team.lead_speed_factor)] + [1.0] * (cfg.scenario.n_robots - 1)
