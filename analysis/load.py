"""Find episode logs under run, sweep or pipeline dirs and turn each into one tidy row.

Metrics are recomputed from the ``/world/state`` observation masks; the learning outcome (greedy weights
in state (1,1)) comes from the log's summary message. Rows are cached beside the logs in
``.museum_rows.json``, keyed by file size and modification time, so a changed log is read again.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from museum.atomic import write_atomic
from museum.metrics import episode_metrics

CACHE = ".museum_rows.json"


def find_logs(dirs: list[Path]) -> list[Path]:
    """Every ``ep_*.mcap`` below the given dirs (or the files themselves), sorted."""
    found: set[Path] = set()
    for d in dirs:
        d = Path(d)
        if d.is_file():
            found.add(d.resolve())
        else:
            found.update(p.resolve() for p in d.rglob("*.mcap") if not p.name.startswith("."))
    return sorted(found)


def row_from_log(path: Path) -> dict:
    """One row of an episode log; raises museum.logs.reader.LogError for a bad file."""
    from museum.logs.reader import read_episode

    log = read_episode(path)
    row = dict(log.summary["row"])
    n_targets = int(row["n_targets"])
    recomputed = episode_metrics(log.observed, n_targets)
    row.update(recomputed)
    row["steps"] = int(log.summary["steps"])
    row["job"] = str(path.parent.parent)
    row["path"] = str(path)
    fields = _config_fields(log.config_yaml)
    row.update(fields)
    if row.get("mode") == "learn":
        row.update(learning_curves(log, fields.get("max_robots_state") or 3, fields.get("q_init", 10.0)))
    return row


CURVE_BINS = 20


def learning_curves(log, max_robots_state: int, q_init: float) -> dict:
    """Per-episode learning history from the log: when each robot froze state (1,1), and binned curves
    (``CURVE_BINS`` equal slices of the episode) of each robot's weight and Q(1,1, .) at the slice end.

    Columns: ``freeze11_r<i>`` (step, -1 never); ``curve_weight_r<i>`` (mean weight in each slice);
    ``curve_q11_r<i>`` (Q row of (1,1) at the end of each slice, q_init before its first decision).
    """
    out: dict = {}
    steps, n_r = log.weight.shape
    edges = np.linspace(0, steps, CURVE_BINS + 1).astype(int)
    s11 = 1 * (max_robots_state + 1) + 1
    dec = log.decisions
    for i in range(n_r):
        out[f"curve_weight_r{i}"] = [
            float(log.weight[a:b, i].mean()) for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
        mine = dec[(dec["robot"] == i) & (dec["state"] == s11)] if len(dec) else dec
        froze = dec[(dec["robot"] == i) & (dec["prev_state"] == s11) & dec["froze_prev"]] if len(dec) else dec
        out[f"freeze11_r{i}"] = int(froze["step"].iloc[0]) if len(froze) else -1
        n_a = len(mine["q"].iloc[0]) if len(mine) else 3
        q_rows = np.array(mine["q"].tolist()) if len(mine) else np.empty((0, n_a))
        at = (
            np.searchsorted(mine["step"].to_numpy() if len(mine) else np.empty(0), edges[1:], side="left") - 1
        )
        out[f"curve_q11_r{i}"] = [q_rows[k].tolist() if k >= 0 else [q_init] * n_a for k in at]
    return out


def _config_fields(config_yaml: str) -> dict:
    """The config fields the report groups by, from the config saved in the log."""
    from omegaconf import OmegaConf

    if not config_yaml:
        return {}
    cfg = OmegaConf.to_container(OmegaConf.create(config_yaml))
    sc = cfg.get("scenario", {})
    out = {
        "sense_radius": sc.get("sense_radius"),
        "robot_sense_radius": sc.get("robot_sense_radius"),
        "robot_speed": sc.get("robot_speed"),
        "full_speed_force": cfg.get("behaviour", {}).get("full_speed_force"),
    }
    learn = cfg.get("learn", {})
    for key in ("alpha", "gamma", "reselect_steps", "freeze_margin", "q_init", "max_robots_state"):
        out[key] = learn.get(key)
    out["target_speed"] = cfg.get("targets", {}).get("speed")
    return out


def _safe_row(path: Path) -> tuple[dict | None, str | None]:
    from museum.logs.reader import LogError

    try:
        return row_from_log(path), None
    except LogError as err:
        return None, str(err)


def load_rows(dirs: list[Path], workers: int = 0) -> tuple[pd.DataFrame, list[str]]:
    """All readable episodes as a DataFrame, and the problems (one line per unreadable file)."""
    logs = find_logs(dirs)
    caches: dict[Path, dict] = {}
    rows: list[dict] = []
    problems: list[str] = []
    todo: list[Path] = []
    for path in logs:
        cache_path = path.parent / CACHE
        if cache_path not in caches:
            try:
                caches[cache_path] = json.loads(cache_path.read_text())
            except (OSError, ValueError):
                caches[cache_path] = {}
        st = path.stat()
        hit = caches[cache_path].get(path.name)
        if hit and hit["size"] == st.st_size and hit["mtime_ns"] == st.st_mtime_ns:
            rows.append(hit["row"])
        else:
            todo.append(path)
    n = workers or len(os.sched_getaffinity(0))
    if todo:
        if n > 1 and len(todo) > 8:
            with ProcessPoolExecutor(n) as pool:
                results = list(pool.map(_safe_row, todo, chunksize=8))
        else:
            results = [_safe_row(p) for p in todo]
        for path, (row, err) in zip(todo, results, strict=True):
            if err is not None:
                problems.append(err)
                continue
            rows.append(row)
            st = path.stat()
            caches[path.parent / CACHE][path.name] = {
                "size": st.st_size,
                "mtime_ns": st.st_mtime_ns,
                "row": row,
            }
        for cache_path, content in caches.items():
            try:
                write_atomic(cache_path, json.dumps(content))
            except OSError:
                pass  # a read-only log dir still gets its report, just without a cache
    frame = pd.DataFrame(rows)
    if not frame.empty:
        frame = frame.sort_values(["scenario", "team", "n_robots", "mode", "episode"], kind="stable")
    return frame.reset_index(drop=True), problems
