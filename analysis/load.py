"""Find episode logs under run, sweep or pipeline dirs and turn each into one tidy row.

Metrics are recomputed from the ``/world/state`` observation masks; the learning outcome (greedy weights
in state (1,1)) comes from the log's summary message. Rows are cached beside the logs in
``.museum_rows.json``, keyed by file size and modification time, so a changed log is read again.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from museum.atomic import write_atomic
from museum.config import PARAMETER_SECTIONS, section_columns
from museum.metrics import METRIC_NAMES, episode_metrics

CACHE = ".museum_rows.json"


ROWS_VERSION = 2
"""cached rows of another version are read again (2: every config field is a column)"""
# every row has these columns, so a report on logs without (say) a learning run lacks values, not columns
COLUMNS = (*section_columns(("mode", *PARAMETER_SECTIONS)), "tag", "seed", "steps", "episode", *METRIC_NAMES,
           "weight_diff_level", "weight_diff", "tracker", "visited_11", "frozen_11", "job", "path", "config_id",
           "identity")  # fmt: skip


def find_logs(dirs: list[Path]) -> tuple[list[Path], list[str]]:
    """Every ``*.mcap`` file below the given dirs (or the files themselves), sorted; and a problem line for
    each ``*.mcap`` entry that is not a readable file (a directory, a broken link)."""
    found: set[Path] = set()
    problems: list[str] = []
    for d in dirs:
        d = Path(d)
        candidates = [d] if not d.is_dir() else [p for p in d.rglob("*.mcap") if not p.name.startswith(".")]
        for p in candidates:
            if p.is_file():
                found.add(p.resolve())
            else:
                problems.append(f"{p}: not an episode log (a directory or a broken link)")
    return sorted(found), problems


def row_from_log(path: Path) -> dict:
    """One row of an episode log; raises museum.logs.reader.LogError for a bad file."""
    from museum.logs.reader import LogError

    try:
        return _row_from_log(path)
    except LogError:
        raise
    except Exception as err:  # a museum profile but contents this version does not understand
        raise LogError(
            f"{path}: not a museum episode log this version can read ({type(err).__name__}: {err})"
        ) from err


def _row_from_log(path: Path) -> dict:
    from museum.config import IDENTITY_EXCLUDES, config_columns, flatten, identity_hash
    from museum.logs.reader import LogError, read_episode

    log = read_episode(path)
    row = dict(log.summary["row"])
    full = log.summary.get("identity")
    try:
        tree = _parse_yaml(log.config_yaml)  # the config metadata must be YAML even when unused
    except Exception as err:
        raise LogError(f"{path}: its config metadata is not valid YAML ({type(err).__name__})") from err
    if isinstance(full, dict):
        ident = {k: v for k, v in full.items() if k != "seed"}  # an arm pools seeds, nothing else
        row["config_id"] = identity_hash(ident)
        row["identity"] = json.dumps(ident, sort_keys=True)
    row["seed"] = str(row["seed"])  # seeds go up to 2**128: text fits every output (CSV, parquet, JSON)
    n_targets = int(row["n_targets"])
    recomputed = episode_metrics(log.observed, n_targets)
    row.update(recomputed)
    row["steps"] = int(log.summary["steps"])
    row["job"] = str(path.parent.parent)
    row["path"] = str(path)
    # every config field as a column, from the log's identity; a log without one: from its config
    source = full if isinstance(full, dict) else flatten(tree if isinstance(tree, dict) else {})
    fields = config_columns({k: v for k, v in source.items() if k not in IDENTITY_EXCLUDES and k != "seed"})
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
    from museum.states import state_index

    s11 = state_index(1, 1, 1, max_robots_state)  # every cap is >= 1, so the target cap does not matter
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


def _parse_yaml(text: str):
    """The config metadata as plain data (libyaml's C parser when present: 10x OmegaConf's)."""
    import yaml

    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _read_cache(path: Path) -> dict:
    """The row cache of one folder; anything unreadable or odd in it is ignored (and rebuilt)."""
    try:
        content = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return content if isinstance(content, dict) else {}


def _valid_hit(hit, st) -> bool:
    return (
        isinstance(hit, dict)
        and isinstance(hit.get("row"), dict)
        and hit.get("size") == st.st_size
        and hit.get("mtime_ns") == st.st_mtime_ns
        and hit.get("version") == ROWS_VERSION  # rows cached by another version are read again
    )


def _safe_row(path: Path) -> tuple[dict | None, str | None]:
    from museum.logs.reader import LogError

    try:
        return row_from_log(path), None
    except LogError as err:
        return None, str(err)


def load_rows(dirs: list[Path], workers: int = 0) -> tuple[pd.DataFrame, list[str]]:
    """All readable episodes as a DataFrame, and the problems (one line per unreadable file)."""
    logs, problems = find_logs(dirs)
    caches: dict[Path, dict] = {}
    rows: list[dict] = []
    todo: list[Path] = []
    for path in logs:
        cache_path = path.parent / CACHE
        if cache_path not in caches:
            caches[cache_path] = _read_cache(cache_path)
        try:
            st = path.stat()
        except OSError as err:
            problems.append(f"{path}: cannot be read ({err.strerror})")
            continue
        hit = caches[cache_path].get(path.name)
        if _valid_hit(hit, st):
            rows.append(hit["row"])
        else:
            todo.append(path)
    n = workers or len(os.sched_getaffinity(0))
    if todo:
        if n > 1 and len(todo) > 8:
            from museum.pools import process_pool

            with process_pool(n, preload=("analysis.load",)) as pool:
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
                "version": ROWS_VERSION,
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
    for column in COLUMNS:
        if column not in frame:
            frame[column] = None
    if not frame.empty:
        frame = frame.sort_values(["scenario", "team", "n_robots", "mode", "episode"], kind="stable")
    return frame.reset_index(drop=True), problems
