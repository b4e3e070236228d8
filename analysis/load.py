"""Find episode logs under run, sweep or pipeline dirs and turn each into one tidy row.

A row is read from a log's light channels alone (``museum.logs.reader.read_events``: the summary, the
config metadata and the weight and decision events, ``ROW_TOPICS``), never from its full-rate
``/world/state`` and pose chunks, which the writer keeps apart: the metrics and the learning outcome come
from the summary message, the learning curves from the events. Rows are cached beside the logs in
``.museum_rows.json``, keyed by file size and modification time, so a changed log is read again.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from museum.analysis.log_files import ROW_CACHE as CACHE
from museum.analysis.log_files import find_logs
from museum.config import ACTION_NAMES, PARAMETER_SECTIONS, section_columns
from museum.files.written import write_recorded
from museum.model.metrics import METRIC_NAMES

ROW_TOPICS = ("/episode/summary", "/robots/weight", "/robots/decision")
"""the channels a row is read from; not the rewards, which share the decisions' chunks but no column of a
row (their blocks are as large as the decisions')"""


ROWS_VERSION = 4
"""cached rows of another version are read again (2: every config field is a column; 3: metrics from the
summary, curves from the events; 4: the code and the episode's identity)"""
# every row has these columns, so a report on logs without (say) a learning run lacks values, not columns
COLUMNS = (*section_columns(("mode", *PARAMETER_SECTIONS)), "tag", "seed", "steps", "episode", *METRIC_NAMES,
           "weight_diff_level", "weight_diff", "tracker", "visited_11", "frozen_11", "job", "path", "config_id",
           "identity", "code", "episode_key", "row_digest")  # fmt: skip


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
    from museum.logs.reader import LogError, read_events
    from museum.model.provenance import UNKNOWN_CODE, episode_key

    log = read_events(path, ROW_TOPICS)
    row = dict(log.summary["row"])
    missing = [name for name in METRIC_NAMES if name not in row]
    if missing:
        raise LogError(f"{path}: its summary row lacks the metrics {', '.join(missing)}")
    full = log.summary.get("identity")
    try:
        tree = _parse_yaml(log.config_yaml)  # the config metadata must be YAML even when unused
    except Exception as err:
        raise LogError(f"{path}: its config metadata is not valid YAML ({type(err).__name__})") from err
    code = row.get("code") or log.summary.get("code") or UNKNOWN_CODE
    row["code"] = code if isinstance(code, str) else UNKNOWN_CODE
    if isinstance(full, dict):
        ident = {k: v for k, v in full.items() if k != "seed"}  # an arm pools seeds, nothing else
        row["config_id"] = identity_hash(ident)
        row["identity"] = json.dumps(ident, sort_keys=True)
        row["episode_key"] = episode_key(identity_hash(full), row["code"], log.summary["episode"])
    row["seed"] = str(row["seed"])  # seeds go up to 2**128: text fits every output (CSV, parquet, JSON)
    row["steps"] = int(log.summary["steps"])
    row.update(placed(path))
    # every config field as a column, from the log's identity; a log without one: from its config
    source = full if isinstance(full, dict) else flatten(tree if isinstance(tree, dict) else {})
    fields = config_columns({k: v for k, v in source.items() if k not in IDENTITY_EXCLUDES and k != "seed"})
    row.update(fields)
    if row.get("mode") == "learn":
        n_robots = int(fields.get("n_robots") or row["n_robots"])
        curves = learning_curves(
            log.events,
            row["steps"],
            n_robots,
            fields.get("max_robots_state") or 3,
            fields.get("q_init", 10.0),
        )
        row.update(curves)
    return row


CURVE_BINS = 20


def weights_per_step(weights: dict[str, np.ndarray], steps: int, n_robots: int) -> np.ndarray:
    """The (n_robots, steps) float32 weights, rebuilt from the weight-change events (every robot has one
    at step 0, and one at each step its weight changed): each value repeated until the next change."""
    out = np.empty((n_robots, steps), dtype=np.float32)
    for i in range(n_robots):
        mine = weights["robot"] == i
        changes, values = weights["step"][mine], weights["weight"][mine].astype(np.float32)
        if not len(changes) or changes[0] != 0:
            raise ValueError(f"robot {i} has no weight event at step 0")
        out[i] = np.repeat(values, np.diff(changes, append=steps))
    return out


def learning_curves(
    events: dict[str, dict[str, np.ndarray]], steps: int, n_r: int, max_robots_state: int, q_init: float
) -> dict:
    """Per-episode learning history from a log's events: when each robot froze state (1,1), and binned
    curves (``CURVE_BINS`` equal slices of the episode) of each robot's weight and Q(1,1, .) at the slice
    end.

    Columns: ``freeze11_r<i>`` (step, -1 never); ``curve_weight_r<i>`` (mean weight in each slice);
    ``curve_q11_r<i>`` (Q row of (1,1) at the end of each slice, q_init before its first decision).
    """
    out: dict = {}
    weight = weights_per_step(events["/robots/weight"], steps, n_r)
    edges = np.linspace(0, steps, CURVE_BINS + 1).astype(int)
    from museum.model.states import state_index

    s11 = state_index(1, 1, 1, max_robots_state)  # every cap is >= 1, so the target cap does not matter
    dec = events.get("/robots/decision")
    n_a = dec["q"].shape[1] if dec is not None else len(ACTION_NAMES)
    # one mean per slice for all robots: each robot's row is contiguous, so each mean is the one numpy
    # gives that robot's slice alone (the same pairwise sum, the same bits); an episode shorter than
    # CURVE_BINS steps has empty slices, NaN (no data) without numpy's warning
    slice_means = np.array(
        [
            weight[:, a:b].mean(axis=1) if b > a else np.full(n_r, np.nan)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )
    in_s11 = dec["state"] == s11 if dec is not None else None
    for i in range(n_r):
        out[f"curve_weight_r{i}"] = slice_means[:, i].tolist()
        if dec is None:
            out[f"freeze11_r{i}"] = -1
            out[f"curve_q11_r{i}"] = [[q_init] * n_a for _ in edges[1:]]
            continue
        robot = dec["robot"] == i
        froze = np.flatnonzero(robot & (dec["prev_state"] == s11) & dec["froze_prev"])
        out[f"freeze11_r{i}"] = int(dec["step"][froze[0]]) if len(froze) else -1
        mine = np.flatnonzero(robot & in_s11)
        at = np.searchsorted(dec["step"][mine], edges[1:], side="left") - 1
        q_rows = dec["q"][mine[np.maximum(at, 0)]].tolist() if len(mine) else []  # the rows it reports
        out[f"curve_q11_r{i}"] = [q_rows[b] if k >= 0 else [q_init] * n_a for b, k in enumerate(at.tolist())]
    return out


@functools.lru_cache(maxsize=64)
def _parse_yaml(text: str):
    """The config metadata as plain data (libyaml's C parser when present: 10x OmegaConf's). Cached by
    text, since every episode of a job has the same config: callers must not change what it returns."""
    import yaml

    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _read_cache(path: Path) -> dict:
    """The row cache of one folder; anything unreadable or odd in it is ignored (and rebuilt)."""
    try:
        content = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return content if isinstance(content, dict) else {}


ROW_SOURCES = (
    "analysis/load.py",
    "config.py",
    "model/metrics.py",
    "model/states.py",
    "logs/reader.py",
    "logs/schemas.py",
    "logs/wire.py",
)
"""the code that turns a log into its row, inside the museum package: a cached row is used only while these
are as they were"""


@functools.cache
def rows_code() -> str:
    """A digest of ``ROW_SOURCES`` as they are now (their bytes: a false miss only reads a log again)."""
    import museum

    root = Path(museum.__file__).parent
    digest = hashlib.sha256(str(ROWS_VERSION).encode())
    for name in ROW_SOURCES:
        digest.update(name.encode() + b"\0" + (root / name).read_bytes())
    return digest.hexdigest()[:32]


def _valid_hit(hit, fingerprint: str | None) -> bool:
    """A cached row may stand for its log: cached by this code, from this content, and unaltered since."""
    if not (
        isinstance(hit, dict)
        and isinstance(hit.get("row"), dict)
        and fingerprint is not None
        and hit.get("fingerprint") == fingerprint
        and hit.get("code") == rows_code()
    ):
        return False
    row = hit["row"]
    digest = row.get("row_digest")
    return isinstance(digest, str) and digest == row_digest(
        {k: v for k, v in row.items() if k != "row_digest"}
    )


def placed(path: Path) -> dict[str, str]:
    """The columns of a row that say where its log is (its job is the folder above ``episodes/``): the only
    ones not read from the log's contents, so a copied or moved log keeps every other column."""
    return {"job": str(path.parent.parent), "path": str(path)}


def moved(row: dict, path: Path) -> dict:
    """A cached row of the log now at ``path``: the same row if it is where it was read, else the row with
    this place and the digest of that (a folder copied or moved with its row cache and file times)."""
    if row.get("path") == str(path):
        return row
    out = {k: v for k, v in row.items() if k != "row_digest"} | placed(path)
    out["row_digest"] = row_digest(out)
    return out


def row_digest(row: dict) -> str:
    """A digest of a row's content: the report reuses a stage's result while its rows' digests stay the
    same (``analysis.stage_cache``)."""
    return hashlib.sha256(json.dumps(row, sort_keys=True).encode()).hexdigest()[:32]


def _safe_row(path: Path) -> tuple[dict | None, str | None]:
    from museum.logs.reader import LogError

    try:
        row = row_from_log(path)
    except LogError as err:
        return None, str(err)
    row["row_digest"] = row_digest(row)
    return row, None


READ_AHEAD_HEAD, READ_AHEAD_TAIL = 64 * 1024, 16 * 1024
"""bytes of each log the OS is asked to fetch ahead: the head holds the header, the metadata and (for
most logs) the light chunk; the tail the summary section and the footer"""


def ask_to_read_ahead(paths: list[Path]) -> None:
    """Ask the OS to start reading the head and tail of every log now, all at once: from a cold disk,
    workers reading one log after another wait on each read in turn (Linux; elsewhere nothing)."""
    if not hasattr(os, "posix_fadvise"):
        return
    for path in paths:
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            continue  # the worker reports it
        try:
            size = os.fstat(fd).st_size
            os.posix_fadvise(fd, 0, min(size, READ_AHEAD_HEAD), os.POSIX_FADV_WILLNEED)
            tail = max(0, size - READ_AHEAD_TAIL)
            os.posix_fadvise(fd, tail, size - tail, os.POSIX_FADV_WILLNEED)
        except OSError:
            pass
        finally:
            os.close(fd)


def load_rows(
    dirs: list[Path],
    workers: int = 0,
    pool=None,
    while_starting: Callable[[], None] | None = None,
    notes: list[str] | None = None,
) -> tuple[pd.DataFrame, list[str]]:
    """All readable episodes as a DataFrame, and the problems (one line per unreadable file). Logs not in
    the row cache are read in ``pool`` (a ``museum.jobs.pools.LazyPool``) when given, else in a pool of
    ``workers`` processes (0: one per CPU) made here; ``while_starting`` runs while its workers start.
    ``notes`` receives one line when cached rows failed their check (their logs are read again)."""
    from museum.logs.reader import log_fingerprint

    logs, problems = find_logs(dirs)
    caches: dict[Path, dict] = {}
    changed: set[Path] = set()  # the caches to write back
    rows: list[dict] = []
    todo: list[Path] = []
    prints: dict[Path, str | None] = {}
    stale: dict[Path, int] = {}  # cache files whose entries failed their check, and how many
    for path in logs:
        cache_path = path.parent / CACHE
        if cache_path not in caches:
            caches[cache_path] = _read_cache(cache_path)
        if not os.access(path, os.R_OK):
            problems.append(f"{path}: cannot be read (permission denied)")
            continue
        prints[path] = log_fingerprint(path)
        hit = caches[cache_path].get(path.name)
        if _valid_hit(hit, prints[path]):
            row = moved(hit["row"], path)
            if row is not hit["row"]:
                hit["row"] = row
                changed.add(cache_path)
            rows.append(row)
        else:
            if hit is not None:
                stale[cache_path] = stale.get(cache_path, 0) + 1
            todo.append(path)
    if stale and notes is not None:
        where = ", ".join(str(p) for p in sorted(stale)[:3]) + (" ..." if len(stale) > 3 else "")
        notes.append(
            f"{sum(stale.values())} cached row(s) no longer matched their log or the analysis code "
            f"({where}); read those logs again"
        )
    from museum.jobs.pools import cpu_count

    n = workers or cpu_count()
    if todo:
        if n > 1 and len(todo) > 8:
            from museum.jobs.pools import process_pool

            ask_to_read_ahead(todo)
            if pool is not None:
                pool.start_in_background()
                if while_starting is not None:
                    while_starting()
                results = list(pool.get().map(_safe_row, todo, chunksize=8))
            else:
                with process_pool(n, preload=("museum.analysis.load",)) as own:
                    results = list(own.map(_safe_row, todo, chunksize=8))
        else:
            results = [_safe_row(p) for p in todo]
        for path, (row, err) in zip(todo, results, strict=True):
            if err is not None:
                problems.append(err)
                continue
            rows.append(row)
            caches[path.parent / CACHE][path.name] = {
                "code": rows_code(),
                "fingerprint": prints[path],
                "row": row,
            }
            changed.add(path.parent / CACHE)
    for cache_path in sorted(changed):
        try:
            write_recorded(cache_path, json.dumps(caches[cache_path]))
        except OSError:
            pass  # a read-only log dir still gets its report, just without a cache
    frame = pd.DataFrame(rows)
    for column in COLUMNS:
        if column not in frame:
            frame[column] = None
    if not frame.empty:
        frame = frame.sort_values(["scenario", "team", "n_robots", "mode", "episode"], kind="stable")
    return frame.reset_index(drop=True), problems


def drop_duplicate_episodes(frame: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """Each episode once: of rows with the same ``episode_key`` (configuration, seed, code and index --
    copies of a folder, a rerun into another folder), the first by path is kept. Returns the rows kept and
    one problem line saying how many were set aside and where (none: no line)."""
    if frame.empty or "episode_key" not in frame:
        return frame, []
    ranked = frame.assign(_order=frame["path"].astype(str)).sort_values("_order", kind="stable")
    keyed = ranked["episode_key"].notna()
    dup_index = ranked.index[keyed & ranked["episode_key"].duplicated(keep="first")]
    if not len(dup_index):
        return frame, []
    jobs = sorted(frame.loc[dup_index, "job"].astype(str).unique())
    shown = ", ".join(jobs[:3]) + (f" and {len(jobs) - 3} more" if len(jobs) > 3 else "")
    line = (
        f"set aside {len(dup_index)} duplicate episode(s): copies of episodes counted already (the same "
        f"configuration, seed, code and episode index), in {shown}; each episode is counted once"
    )
    return frame.drop(index=dup_index), [line]
