"""The museum world as a PettingZoo ``ParallelEnv``, stepping the same compiled functions as ``museum.run``.

    from museum.env import parallel_env
    env = parallel_env(overrides=["scenario=extended"], decision_steps=100)
    obs, infos = env.reset(seed=0)
    obs, rewards, terminations, truncations, infos = env.step({a: 1 for a in env.agents})

Agents ``robot_0 .. robot_{n-1}``. Actions: ``discrete`` -- an index into ``learn.weights``, the paper's
choice of attraction weight, held for ``decision_steps`` simulation steps while the behaviour network
steers; ``velocity`` -- a 2-D velocity in units of the robot's top speed (Box [-1, 1]^2, its norm capped
at 1), as in MPE. Observations: ``paper`` -- the learner's discrete state (targets, robots) as one index
(``museum.model.states``); ``local`` -- (dx, dy) of every target and every other robot, zero where not sensed,
then the robot's own velocity. Rewards: the paper's reward terms, TT + NR + WT summed over the held steps,
plus SC for the change of state. ``infos`` carry the episode's metrics so far. An episode is
``cfg.steps`` simulation steps (then truncated); ``reset(seed=s, options={"episode": k})`` starts episode k
of seed s, exactly the episode ``museum.run`` simulates under ``seed=s`` (a later reset without a seed
starts the next episode).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from museum.config import ACTION_TYPES, OBSERVATION_TYPES, Config, compose, identity, speed_factors
from museum.model.metrics import N_SUMS, metrics_from_sums

RENDER_MODES = ("human", "rgb_array", "rerun")


def parallel_env(
    cfg: Config | None = None,
    *,
    overrides: tuple[str, ...] | list[str] = (),
    action_type: str = "discrete",
    observation_type: str = "paper",
    decision_steps: int = 1,
    render_mode: str | None = None,
) -> MuseumParallelEnv:
    """A ParallelEnv of the world of ``cfg`` (default: the composed ``conf/`` with ``overrides``)."""
    if cfg is None:
        cfg = compose(list(overrides))
    elif overrides:
        raise ValueError("parallel_env: give either cfg or overrides, not both.")
    return MuseumParallelEnv(cfg, action_type, observation_type, decision_steps, render_mode)


def _pettingzoo_base():
    from pettingzoo import ParallelEnv

    return ParallelEnv


class MuseumParallelEnv(_pettingzoo_base()):
    """See the module docstring."""

    metadata = {"name": "museum_v0", "render_modes": list(RENDER_MODES), "is_parallelizable": True}

    def __init__(
        self, cfg: Config, action_type: str, observation_type: str, decision_steps: int, render_mode
    ):
        from gymnasium import spaces

        from museum.model import kernel, kernel_data, states
        from museum.model.episode import kernel_params

        for name, value, allowed in (
            ("action_type", action_type, ACTION_TYPES),
            ("observation_type", observation_type, OBSERVATION_TYPES),
            ("render_mode", render_mode, (None, *RENDER_MODES)),
        ):
            if value not in allowed:
                raise ValueError(f"parallel_env: {name}={value!r} is not allowed; choose one of: {allowed}.")
        if isinstance(decision_steps, bool) or not isinstance(decision_steps, int) or decision_steps < 1:
            raise ValueError(f"parallel_env: decision_steps={decision_steps!r} must be an integer >= 1.")
        self.cfg = cfg
        self.action_type, self.observation_type = action_type, observation_type
        self.decision_steps = decision_steps
        self.render_mode = render_mode
        self._window = None  # render_mode="human": the figure, once drawn; False: no display, said once
        s = cfg.scenario
        self.n_robots, self.n_targets = s.n_robots, s.n_targets
        self.possible_agents = [f"robot_{i}" for i in range(self.n_robots)]
        self.agents: list[str] = []
        self.weights = np.asarray(cfg.learn.weights, dtype=np.float64)
        self.p = kernel_params(cfg)._replace(
            mode=kernel_data.EXTERNAL, external_velocity=action_type == "velocity"
        )
        self.n_states = states.n_states(self.p.max_targets_state, self.p.max_robots_state)
        self._speed_factor = np.asarray(speed_factors(cfg), dtype=np.float64)
        self._speed = self._speed_factor * s.robot_speed
        if action_type == "discrete":
            self._action_space = spaces.Discrete(len(self.weights))
        else:
            self._action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._obs_dim = 2 * self.n_targets + 2 * (self.n_robots - 1) + 2
        if observation_type == "paper":
            self._observation_space = spaces.Discrete(self.n_states)
        else:
            bound = float(np.hypot(s.arena, s.arena))
            self._observation_space = spaces.Box(-bound, bound, (self._obs_dim,), dtype=np.float32)
        self._seed, self._episode = cfg.seed, -1
        self._entry = None
        self._kernel = kernel
        self._identity = identity(cfg)
        """the configuration this env was made for: everything above is derived from it"""

    @functools.cache  # noqa: B019 -- PettingZoo asks for the very same object per agent
    def observation_space(self, agent: str):
        return self._observation_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str):
        return self._action_space

    # --- episode -----------------------------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: dict | None = None):
        from museum.model.episode import (
            episode_streams,
            initial_scene,
            new_memory,
            new_trace,
            new_world,
            onset_targets,
            record_of,
        )
        from museum.model.kernel_data import new_sensing

        self._check_cfg()
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"museum env: reset options={options!r} is not allowed; give a dict such as "
                             "{'episode': 3}, or None.")  # fmt: skip
        options = options or {}  # other keys are left alone: PettingZoo's own tests pass some
        episode = options.get("episode", 0 if seed is not None else self._episode + 1)
        for name, value, high in (("seed", seed, 2**128 - 1), ("options['episode']", episode, 2**63 - 1)):
            if value is not None and not (isinstance(value, int | np.integer) and not isinstance(value, bool)
                                          and 0 <= value <= high):  # fmt: skip
                raise ValueError(f"museum env: reset {name}={value!r} is not allowed; it is an integer in "
                                 f"[0, {high}].")  # fmt: skip
        if seed is not None:
            self._seed = int(seed)
        self._episode = int(episode)
        streams = episode_streams(self._seed, self._episode)
        scene = initial_scene(self.cfg, streams)
        k = self._kernel
        self.world = new_world(scene, streams, self._speed)
        no_trace = new_trace(0, self.n_robots, self.n_targets, len(self.weights), learning=False)
        self.memory = new_memory(self.n_robots, self.n_states, self.weights, 0.0, no_trace.decisions,
                                 streams.explore, n_targets=onset_targets(self.p, self.n_targets),
                                 speed_factor=self._speed_factor)  # fmt: skip
        self.sensing = new_sensing(self.n_robots, self.n_targets)
        self._state = np.zeros(self.n_robots, dtype=np.int64)
        self._prev_state = np.zeros(self.n_robots, dtype=np.int64)
        self.sums = np.zeros(N_SUMS)
        self.rec = record_of(no_trace)  # nothing is recorded
        self._local = np.zeros((self.n_robots if self.observation_type == "local" else 0, self._obs_dim))
        self.reward_terms = np.zeros((self.n_robots, 4))
        """(n_r, 4) each agent's reward terms of its last step: TT, NR, SC, WT (the decision record's order)"""
        self.t = 0
        self.agents = list(self.possible_agents)
        self.sensing = k.observe_grown(self.world, self.sensing, self._state, self.p)
        if self._local.shape[0]:
            k.local_observation(self.world, self.sensing, self.p, self._local)
        self._step = self._compiled_step()
        self._infos = {a: {} for a in self.agents}
        return self._observations(), self._infos

    @property
    def seed(self) -> int:
        """The seed of the current episode (``reset(seed=...)``; the config's before any)."""
        return self._seed

    @property
    def episode(self) -> int:
        """The index of the current episode under ``seed`` (-1 before the first reset)."""
        return self._episode

    @property
    def learning_states(self) -> np.ndarray:
        """Each agent's learning state index now (``museum.model.states``), whatever the observation type."""
        return self._state.copy()

    def record_into(self, trace) -> None:
        """Record every step of the current episode from now on into ``trace`` (a ``museum.model.episode.Trace``
        of ``cfg.steps`` rows), as ``museum.run`` records its own episodes; ``reset`` stops it."""
        from museum.model.episode import record_of

        if trace.weight.shape != (self.cfg.steps, self.n_robots):
            raise ValueError(f"museum env: record_into needs a trace of {self.cfg.steps} steps for "
                             f"{self.n_robots} robots, not {trace.weight.shape}.")  # fmt: skip
        self.rec = record_of(trace)

    def _step_args(self, t_start: int, t_end: int, resumed: bool = False) -> tuple:
        """The arguments of kernel.env_step for steps t_start to t_end - 1."""
        return (self.p, t_start, t_end, self.world, self.sensing, self.memory, self._state, self._prev_state,
                self.sums, self.rec, self.reward_terms, self._local, resumed)  # fmt: skip

    def _compiled_step(self):
        """kernel.env_step's compiled entry point for these argument types: numba's dispatcher spends
        ~240 us per call working out the types of the NamedTuples; the entry point takes ~17 us."""
        step = self._kernel.env_step
        if self._entry is None:
            args = self._step_args(0, 0)
            step(*args)  # 0 steps: compiles or loads, changes nothing
            self._entry = step.overloads[tuple(step.typeof_pyval(a) for a in args)].entry_point
        return self._entry

    def _check_cfg(self) -> None:
        """The env's ``cfg`` is still the configuration it was made for (a changed value is checked and
        named: the env derived its spaces and parameters from the old one)."""
        from museum.config import identity_diff, validate

        now = identity(self.cfg)
        if now == self._identity:
            return
        validate(self.cfg)  # a bad value: ConfigError naming it
        raise ValueError(
            f"museum env: its cfg changed after the env was made ({identity_diff(self._identity, now)}); "
            "the env's spaces and parameters come from the cfg it was made with: make a new env, "
            "parallel_env(cfg=...)."
        )

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("museum env: step() after the episode ended; call reset().")
        if not isinstance(actions, dict):
            raise ValueError(f"museum env: step({actions!r}) is not allowed; give a dict of actions by agent, "
                             f"e.g. {{'robot_0': ...}} for agents robot_0 .. robot_{self.n_robots - 1}.")  # fmt: skip
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ValueError(f"museum env: {unknown[0]!r} is not an agent of this env; agents: "
                             f"robot_0 .. robot_{self.n_robots - 1}.")  # fmt: skip
        parsed = [(i, self._parse_action(agent, actions.get(agent))) for i, agent in enumerate(self.agents)]
        for i, value in parsed:  # all checked before any is applied
            if value is None:
                continue  # an agent left out keeps its previous action
            if self.action_type == "discrete":
                self.memory.weight[i] = self.weights[value]
            else:
                self.world.velocity[i] = value * self._speed[i]
        end = min(self.t + self.decision_steps, self.cfg.steps)
        t, resumed = self.t, False
        while (t := self._step(*self._step_args(t, end, resumed))) >= 0:  # a sensing list outgrew its room
            self.sensing, resumed = self._kernel.grown(self.sensing), True
        self.t = end
        tt, nr, sc, wt = self.reward_terms.T
        rewards = {agent: float(r) for agent, r in zip(self.agents, tt + nr + wt + sc, strict=True)}
        done = self.t >= self.cfg.steps
        obs = self._observations()
        info = {"step": self.t, **metrics_from_sums(self.sums, self.t)}
        infos = dict.fromkeys(self.agents, info)
        terminations = dict.fromkeys(self.agents, False)
        truncations = dict.fromkeys(self.agents, done)
        if self.render_mode == "rerun":
            self.render()
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _parse_action(self, agent: str, a):
        """The weight index or the velocity (in units of top speed, norm <= 1) of one agent's action."""
        if a is None:
            return None
        if self.action_type == "discrete":
            index = weight_index(a, len(self.weights))
            if index is not None:
                return index
            raise ValueError(f"museum env: action {a!r} of {agent} is not allowed; a discrete action is an "
                             f"integer in [0, {len(self.weights) - 1}] (an index into learn.weights).")  # fmt: skip
        v = velocity_values(a)
        if v is None:
            raise ValueError(f"museum env: action {a!r} of {agent} is not allowed; a velocity action is 2 "
                             "finite numbers in [-1, 1] (units of the robot's top speed).")  # fmt: skip
        v = np.clip(v, -1.0, 1.0)
        return v / max(float(np.hypot(v[0], v[1])), 1.0)

    def _observations(self) -> dict:
        if self.observation_type == "paper":
            # a 0-d array of the Discrete space's own dtype (int64), as PettingZoo's api_test wants
            dtype = self._observation_space.dtype
            return {a: np.asarray(s, dtype=dtype) for a, s in zip(self.agents, self._state, strict=True)}
        out = self._local.astype(np.float32)
        return {a: out[i] for i, a in enumerate(self.agents)}

    def state(self) -> np.ndarray:
        """The global state: every robot's and target's position (for centralised critics)."""
        return np.concatenate([self.world.robot_xy.ravel(), self.world.target_xy.ravel()]).astype(np.float32)

    # --- rendering ---------------------------------------------------------------------------------------

    def render(self):
        """rgb_array: a top view (robots blue, targets red, sensing range grey); human: the same view in a
        window, redrawn each call (where there is no display it says so once, and draws nothing); rerun:
        logs the step to the current rerun recording (``rerun.init(...)`` / ``spawn`` it first to see it)."""
        if self.render_mode is None:
            return None
        if self.render_mode in ("rgb_array", "human"):
            frame = top_view(self.world.robot_xy, self.world.target_xy, self.cfg.scenario.arena,
                             self.cfg.scenario.body_diameter, self.p.sense_radius)  # fmt: skip
            if self.render_mode == "rgb_array":
                return frame
            self._show(frame)
            return None
        import rerun as rr

        rr.set_time("step", sequence=self.t)
        r = self.cfg.scenario.body_diameter / 2
        rr.log("world/robots", rr.Points2D(self.world.robot_xy, radii=r, colors=[60, 110, 220]))
        rr.log("world/targets", rr.Points2D(self.world.target_xy, radii=r, colors=[220, 60, 50]))
        return None

    def _show(self, frame: np.ndarray) -> None:
        """Draw ``frame`` in this env's window (render_mode="human")."""
        if self._window is False:
            return
        if self._window is None:
            reason = no_display()
            if reason:
                import warnings

                warnings.warn(f"museum env: render_mode='human' needs a display, and {reason}; nothing is "
                              "drawn. Use render_mode='rgb_array' for frames, or 'rerun' for the rerun viewer.",
                              stacklevel=3)  # fmt: skip
                self._window = False
                return
            import matplotlib.pyplot as plt

            plt.ion()
            fig, ax = plt.subplots(figsize=(5, 5))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(frame))
        fig, image = self._window
        image.set_data(frame)
        fig.canvas.draw_idle()
        fig.canvas.flush_events()

    def close(self) -> None:
        if self._window:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
        self._window = None


def weight_index(a: Any, n_weights: int) -> int | None:
    """A discrete action as an index into learn.weights: an integer (a Python or numpy one, or an integer
    array of one element, as policies' libraries return them) in [0, n_weights); None for anything else."""
    if isinstance(a, bool | np.bool_):
        return None
    value = np.asarray(a) if isinstance(a, np.ndarray | np.integer | int) else None
    if value is None or value.size != 1 or value.dtype.kind not in "iu":
        return None
    index = int(value.reshape(-1)[0])
    return index if 0 <= index < n_weights else None


def velocity_values(a: Any) -> np.ndarray | None:
    """A velocity action as 2 finite float64 numbers (any sequence or array of them); None for anything
    else. Its bounds are the caller's: the env caps them, ``mode=policy`` refuses what lies outside."""
    try:
        v = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return v if v.shape == (2,) and np.isfinite(v).all() else None


def no_display() -> str:
    """Why a window cannot open here ('' when it can): no display server, or matplotlib without an
    interactive backend."""
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "there is none here (DISPLAY and WAYLAND_DISPLAY are unset)"
    import matplotlib

    backend = matplotlib.get_backend().lower()
    if backend in ("agg", "pdf", "ps", "svg", "cairo", "template") or "inline" in backend:
        return f"matplotlib's backend is {backend!r}, which opens no window"
    return ""


def top_view(
    robot_xy, target_xy, arena: float, diameter: float, sense_r: float, size: int = 256
) -> np.ndarray:
    """(size, size, 3) uint8 image of the arena, y up: targets red, robots blue, sensing discs grey."""
    img = np.full((size, size, 3), 255, np.uint8)
    scale = size / arena
    yy, xx = np.mgrid[0:size, 0:size]
    cx, cy = (xx + 0.5) / scale, (size - 1 - yy + 0.5) / scale

    def disc(xy, radius, colour):
        for x, y in np.asarray(xy):
            img[(cx - x) ** 2 + (cy - y) ** 2 <= radius**2] = colour

    disc(robot_xy, sense_r, (235, 235, 235))
    disc(target_xy, max(diameter / 2, 1.5 / scale), (220, 60, 50))
    disc(robot_xy, max(diameter / 2, 1.5 / scale), (60, 110, 220))
    return img
