"""Outside policies as a control mode: ``python -m museum.run mode=policy policy.factory=PKG.MODULE:FACTORY``.

The contract. ``FACTORY(env)`` -- ``FACTORY(env, checkpoint=PATH)`` when ``policy.checkpoint`` is set -- is
called once per episode, after the episode's reset, with a ``museum.env`` ParallelEnv of the job's config
(its ``policy.action_type``, ``policy.observation_type`` and ``policy.decision_steps``; ``env.seed`` and
``env.episode`` name the episode, ``env.action_space(agent)`` and ``env.observation_space(agent)`` say what
goes in and out). It returns the policy: a callable from the agents' observations (a dict by agent, as the
env gives them) to their actions (a dict with every agent, each action inside its space -- the env takes
nothing else here). A policy keeps whatever state it likes between calls; a new one is made each episode.

    # policy.factory=mypkg.policies:largest_weight
    def largest_weight(env):
        largest = len(env.cfg.learn.weights) - 1      # discrete actions index learn.weights

        def policy(observations: dict) -> dict:
            return {agent: largest for agent in observations}

        return policy

Everything else is as for the built-in modes: episode k of seed s starts from the same scene, with the same
target motions, as episode k of every mode; its log has the same topics (``/robots/decision`` records each
action -- a velocity policy's in its ``velocity`` column --, ``/robots/reward`` the paper's reward terms of
each interval between two decisions); its rows, resume, sweeps, launchers, replay, catalog and report are
the same, the report's arm being ``policy:FACTORY`` (``@`` and the checkpoint's digest when there is one).
Two examples ship in ``museum.policies``. A factory that does not import is a config error before any
episode runs; a policy that raises, or returns a missing, unknown or out-of-space action, stops the job with
one paragraph naming the step, the agent and the value (the episodes finished before are kept).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from museum.config import Config, ConfigError, velocity_policy
from museum.jobs.job import JobError

Policy = Callable[[dict[str, Any]], dict[str, Any]]
"""a policy: the agents' observations (by agent) -> their actions (by agent)"""


class PolicyError(JobError):
    """An outside policy failed during an episode (raised, or returned an action the env cannot take)."""


def load_factory(path: str) -> Callable[..., Policy]:
    """The factory ``PKG.MODULE:FACTORY`` names; ConfigError when it does not import or is not callable."""
    import importlib

    module_name, _, attr = path.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except Exception as err:  # a missing module, or one that fails while importing
        raise ConfigError(f"policy.factory={path!r}: module {module_name!r} does not import "
                          f"({type(err).__name__}: {err}); give PKG.MODULE:FACTORY of a module importable "
                          "where the job runs (on sys.path, or pip-installed).") from None  # fmt: skip
    for part in attr.split("."):
        obj = getattr(obj, part, None)
    if not callable(obj):
        raise ConfigError(f"policy.factory={path!r}: module {module_name!r} has no callable {attr!r}; "
                          "give PKG.MODULE:FACTORY, FACTORY(env) returning the policy.")  # fmt: skip
    return obj


def policy_env(cfg: Config):
    """The ``museum.env`` ParallelEnv an outside policy of ``cfg`` (mode=policy) acts in."""
    from museum.env import MuseumParallelEnv

    p = cfg.policy
    return MuseumParallelEnv(cfg, p.action_type, p.observation_type, p.decision_steps, None)


def make_policy(cfg: Config, env) -> Policy:
    """The policy of ``cfg.mode`` for the episode ``env`` has just been reset to."""
    m = cfg.policy
    factory = load_factory(m.factory)
    try:
        policy = factory(env, checkpoint=m.checkpoint) if m.checkpoint is not None else factory(env)
    except Exception as err:
        raise PolicyError(f"policy.factory={m.factory}: the factory raised for episode {env.episode} "
                          f"({type(err).__name__}: {err}).") from None  # fmt: skip
    if not callable(policy):
        raise PolicyError(f"policy.factory={m.factory}: the factory returned {policy!r}, not a callable from the "
                          "agents' observations to their actions.")  # fmt: skip
    return policy


def checked_actions(env, actions: Any, where: str) -> dict[str, Any]:
    """``actions`` when it has exactly the env's agents, each action inside its space; PolicyError naming
    the step (``where``), the agent and the value otherwise."""
    if not isinstance(actions, dict):
        raise PolicyError(f"{where}: the policy returned {actions!r}, not a dict of actions by agent "
                          f"({', '.join(env.agents)}).")  # fmt: skip
    missing = [a for a in env.agents if a not in actions]
    unknown = sorted(str(a) for a in actions if a not in env.agents)
    if missing or unknown:
        problem = f"no action for {missing[0]}" if missing else f"an action for {unknown[0]!r}, not an agent"
        raise PolicyError(f"{where}: the policy returned {problem}; it acts for every agent, "
                          f"{', '.join(env.agents)}, and no other.")  # fmt: skip
    from museum.env import velocity_values, weight_index

    n_weights = len(env.weights)
    for agent in env.agents:
        a = actions[agent]
        if env.action_type == "discrete":
            if weight_index(a, n_weights) is not None:
                continue
            allowed = f"an integer in [0, {n_weights - 1}] (an index into learn.weights)"
        else:
            value = velocity_values(a)
            if value is not None and (np.abs(value) <= 1.0).all():
                continue
            allowed = "2 finite numbers in [-1, 1] (a velocity in units of the robot's top speed)"
        raise PolicyError(f"{where}: the action of {agent} is {a!r}, which is outside its space; a "
                          f"{env.action_type} action is {allowed}.")  # fmt: skip
    return actions


def run_policy_episode(cfg: Config, episode: int, record: bool = False):
    """Episode ``episode`` of ``cfg`` (mode=policy) as an ``EpisodeResult``, as ``run_episode`` gives the
    built-in modes': the policy acts every ``policy.decision_steps`` steps; each action is a decision row
    (``museum.model.kernel_data.DECISION_FIELDS``; a velocity policy's (vx, vy) in two more columns) carrying the
    reward terms of the interval that ended there."""
    from museum.env import weight_index
    from museum.model.episode import EpisodeResult, new_trace
    from museum.model.kernel_data import DECISION_COLUMN, N_DECISION_FIELDS, VELOCITY_COLUMNS
    from museum.model.metrics import metrics_from_sums

    start = time.perf_counter()
    m = cfg.policy
    env = policy_env(cfg)
    observations, _ = env.reset(seed=cfg.seed, options={"episode": episode})
    n_r, n_t = env.n_robots, env.n_targets
    trace = new_trace(cfg.steps if record else 0, n_r, n_t, 0, learning=False)
    if record:
        env.record_into(trace)
    policy = make_policy(cfg, env)
    velocity = velocity_policy(cfg)
    width = N_DECISION_FIELDS + (VELOCITY_COLUMNS if velocity else 0)
    col = DECISION_COLUMN
    rows: list[np.ndarray] = []
    prev_state = np.full(n_r, -1, dtype=np.int64)
    terms = np.zeros((n_r, 4))  # TT, NR, SC, WT of the interval that ends at this decision
    total = np.zeros(n_r)  # the env's reward for that interval
    while env.agents:
        t = env.t
        where = f"policy.factory={m.factory}, episode {episode}, step {t}"
        try:
            actions = policy(observations)
        except Exception as err:
            raise PolicyError(f"{where}: the policy raised {type(err).__name__}: {err}") from None
        actions = checked_actions(env, actions, where)
        state = env.learning_states
        block = np.zeros((n_r, width))
        block[:, col["step"]] = t
        block[:, col["robot"]] = np.arange(n_r)
        block[:, col["prev_state"]] = prev_state
        block[:, col["state"]] = state
        for i, agent in enumerate(env.agents):
            if velocity:
                block[i, N_DECISION_FIELDS:] = np.asarray(actions[agent], dtype=np.float64)
                block[i, col["weight"]] = env.memory.weight[i]
            else:
                action = weight_index(actions[agent], len(env.weights))
                block[i, col["action"]] = action
                block[i, col["weight"]] = env.weights[action]
        tt, nr, sc, wt = terms.T
        block[:, col["reward_tt"]], block[:, col["reward_nr"]] = tt, nr
        block[:, col["reward_sc"]], block[:, col["reward_wt"]] = sc, wt
        block[:, col["reward"]] = total
        rows.append(block)
        observations, rewards, *_ = env.step(actions)
        terms = env.reward_terms.copy()
        total = np.array([rewards[agent] for agent in actions])
        prev_state = state
    decisions = np.concatenate(rows) if rows else np.zeros((0, width))
    trace.decisions = decisions if record else decisions[:0]
    memory = env.memory
    return EpisodeResult(
        episode=episode,
        seed=cfg.seed,
        metrics=metrics_from_sums(env.sums, cfg.steps),
        q=memory.q,
        frozen=memory.frozen,
        freeze_step=memory.freeze_step,
        visits=memory.visits,
        updates=memory.updates,
        trace=trace if record else None,
        seconds=time.perf_counter() - start,
    )


def check_policy(cfg: Config) -> None:
    """Before a job of mode=policy runs: its factory imports (ConfigError naming it otherwise)."""
    load_factory(cfg.policy.factory)
