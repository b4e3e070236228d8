"""A rerun recording of one episode, built from its MCAP log alone (MCAP is the truth, rerun a view).

Everything goes through rerun's columnar ``send_columns``: a 20000-step episode is a handful of calls,
not 20000 rows. Timelines: ``step`` (sequence) and ``time`` (simulated seconds).

Entities: ``world/arena`` (outline), ``world/robots`` and ``world/targets`` (discs with their true radii),
``world/sensing`` (each robot's target-sensing disc), ``world/observing`` (a line from each robot to each
target it observes: who tracks what), ``world/paths`` (whole trajectories), ``robots/r<i>/weight``,
``robots/r<i>/reward/<term>``, ``robots/r<i>/q/t<targets>r<robots>/<action>`` and ``robots/decisions``
(a text log of decisions and freezes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from museum.config import action_name
from museum.logs.reader import EpisodeLog

PALETTE = np.array(
    [[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189], [140, 86, 75],
     [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]],
    dtype=np.uint8,
)  # fmt: skip
TARGET_COLOR = np.array([230, 30, 30], dtype=np.uint8)


def _scene(log: EpisodeLog) -> dict:
    """Arena side, body radius and sensing radius from the config saved in the log."""
    from omegaconf import OmegaConf

    cfg = OmegaConf.to_container(OmegaConf.create(log.config_yaml)) if log.config_yaml else {}
    scenario = cfg.get("scenario", {})
    extent = float(max(log.robot_xy.max(), log.target_xy.max()))
    return {
        "arena": float(scenario.get("arena", np.ceil(extent))),
        "radius": float(scenario.get("body_diameter", 0.1)) / 2,
        "sense": float(scenario.get("sense_radius", 1.0)),
        "state_width": int(cfg.get("learn", {}).get("max_robots_state", 3)) + 1,
    }


def _colors(n: int) -> np.ndarray:
    return PALETTE[np.arange(n) % len(PALETTE)]


def _times(steps: np.ndarray, dt: float):
    import rerun as rr

    return [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("time", duration=steps * dt)]


def build_recording(log: EpisodeLog, rec) -> None:
    """Send the whole episode in ``log`` to the rerun RecordingStream ``rec``."""
    import rerun as rr

    scene = _scene(log)
    steps, n_r = log.weight.shape
    n_t = log.target_xy.shape[1]
    step_index = np.arange(steps)
    times = _times(step_index, log.dt)
    colors = _colors(n_r)
    L = scene["arena"]
    rec.log(
        "world/arena",
        rr.LineStrips2D([[[0, 0], [L, 0], [L, L], [0, L], [0, 0]]], colors=[[90, 90, 90]]),
        static=True,
    )
    labels = [f"r{i}" for i in range(n_r)]
    rec.log(
        "world/robots",
        rr.Points2D.from_fields(radii=scene["radius"], colors=colors, labels=labels),
        static=True,
    )
    rec.log("world/targets", rr.Points2D.from_fields(radii=scene["radius"], colors=TARGET_COLOR), static=True)
    faint = np.concatenate([colors, np.full((n_r, 1), 40, np.uint8)], axis=1)
    rec.log(
        "world/sensing",
        rr.Points2D.from_fields(radii=scene["sense"], colors=faint, draw_order=-10.0),
        static=True,
    )
    paths = [log.robot_xy[:, i].astype(np.float32) for i in range(n_r)]
    paths += [log.target_xy[:, j].astype(np.float32) for j in range(n_t)]
    path_colors = np.concatenate([colors, np.repeat(TARGET_COLOR[None], n_t, axis=0)])
    rec.log(
        "world/paths", rr.LineStrips2D(paths, colors=path_colors, radii=0.005, draw_order=-20.0), static=True
    )

    per_step = np.full(steps, n_r)
    robot_positions = log.robot_xy.reshape(-1, 2)
    rec.send_columns(
        "world/robots", times, rr.Points2D.columns(positions=robot_positions).partition(per_step)
    )
    rec.send_columns(
        "world/sensing", times, rr.Points2D.columns(positions=robot_positions).partition(per_step)
    )
    rec.send_columns(
        "world/targets",
        times,
        rr.Points2D.columns(positions=log.target_xy.reshape(-1, 2)).partition(np.full(steps, n_t)),
    )
    _send_observing(rec, log, times, colors)
    for i in range(n_r):
        rec.send_columns(
            f"robots/r{i}/weight", times, rr.Scalars.columns(scalars=log.weight[:, i].astype(np.float64))
        )
    _send_learning(rec, log, colors, scene["state_width"])


def _send_observing(rec, log: EpisodeLog, times, colors: np.ndarray) -> None:
    """One segment robot -> target for every observation of every step."""
    import rerun as rr

    from museum.model.metrics import observation_bits

    steps = log.observed.shape[0]
    t_idx, r_idx, j_idx = np.nonzero(observation_bits(log.observed, log.target_xy.shape[1]))
    segments = np.stack([log.robot_xy[t_idx, r_idx], log.target_xy[t_idx, j_idx]], axis=1)
    counts = np.bincount(t_idx, minlength=steps)
    rec.send_columns(
        "world/observing",
        times,
        rr.LineStrips2D.columns(strips=list(segments), colors=colors[r_idx]).partition(counts),
    )


def _send_learning(rec, log: EpisodeLog, colors: np.ndarray, width: int) -> None:
    """Rewards, Q values and a text log of decisions and freezes, at the decision steps."""
    import rerun as rr

    if log.decisions.empty:
        return
    dec = log.decisions
    for i in sorted(dec["robot"].unique()):
        mine = dec[dec["robot"] == i]
        for state, group in mine.groupby("state"):
            q = np.array(group["q"].tolist())
            name = f"t{state // width}r{state % width}"  # state (targets, robots)
            for a in range(q.shape[1]):
                rec.send_columns(
                    f"robots/r{i}/q/{name}/{action_name(a)}",
                    _times(group["step"].to_numpy(), log.dt),
                    rr.Scalars.columns(scalars=q[:, a]),
                )
    if not log.rewards.empty:
        for i, group in log.rewards.groupby("robot"):
            for term in ("tt", "nr", "sc", "wt", "total"):
                rec.send_columns(
                    f"robots/r{i}/reward/{term}",
                    _times(group["step"].to_numpy(), log.dt),
                    rr.Scalars.columns(scalars=group[term].to_numpy(np.float64)),
                )
    names = np.array([action_name(a) for a in range(int(dec["action"].max()) + 1)])
    text = [
        f"r{r} step {s}: state ({s_t},{s_r}) -> {names[a]} weight {w:g}"
        + (" (explored)" if e else "")
        + (" [frozen]" if f else "")
        + (f"; froze state ({p // width},{p % width})" if fp else "")
        for r, s, s_t, s_r, a, w, e, f, fp, p in dec[
            [
                "robot",
                "step",
                "state_targets",
                "state_robots",
                "action",
                "weight",
                "explored",
                "frozen",
                "froze_prev",
                "prev_state",
            ]
        ].itertuples(index=False)
    ]
    levels = np.where(dec["froze_prev"].to_numpy(bool), "WARN", "INFO")
    rec.send_columns(
        "robots/decisions",
        _times(dec["step"].to_numpy(), log.dt),
        rr.TextLog.columns(text=text, level=levels, color=colors[dec["robot"].to_numpy()]),
    )


def blueprint(log: EpisodeLog):
    """The viewer's layout: the arena large on the left; on the right every robot's weight in one plot,
    each robot's rewards and Q values grouped in a tab, and the decision log; the time cursor on ``step``."""
    import rerun.blueprint as rrb

    scene = _scene(log)
    n_r = log.weight.shape[1]
    L = scene["arena"]
    per_robot = [
        rrb.Vertical(
            rrb.TimeSeriesView(name=f"r{i} reward", origin=f"robots/r{i}/reward"),
            rrb.TimeSeriesView(name=f"r{i} Q(state, action)", origin=f"robots/r{i}/q"),
            name=f"r{i}",
        )
        for i in range(n_r)
    ]
    right = [rrb.TimeSeriesView(name="attraction weights", origin="robots", contents="robots/*/weight")]
    if not log.decisions.empty:
        right += [
            rrb.Tabs(*per_robot, name="learning"),
            rrb.TextLogView(name="decisions", origin="robots/decisions"),
        ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(
                name="arena", origin="world", visual_bounds=rrb.VisualBounds2D(x_range=[0, L], y_range=[0, L])
            ),
            rrb.Vertical(*right, row_shares=[1, 2, 1][: len(right)]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="step"),
        collapse_panels=False,
    )


def save_rrd(log: EpisodeLog, out: str | Path) -> Path:
    """Write the recording of ``log`` to ``out`` (.rrd), atomically."""

    from museum.files.atomic import atomic_open

    out = Path(out)
    rec = recording_for(log)
    memory = rec.memory_recording()
    rec.send_blueprint(blueprint(log))
    build_recording(log, rec)
    rec.flush()
    with atomic_open(out) as stream:
        stream.write(memory.drain_as_bytes())
    return out


def recording_for(log: EpisodeLog):
    """A RecordingStream whose id is fixed by the episode, so a replay of the same log is the same recording."""
    import rerun as rr

    return rr.RecordingStream("museum", recording_id=f"{log.path.stem}-seed{log.summary.get('seed')}")
