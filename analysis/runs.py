"""``python -m analysis.runs [DIR ...]`` (``museum-runs``): the catalog of every job stored under some dirs.

One row per job dir (a folder with ``episodes/`` or Hydra's ``.hydra/``), from what is stored
-- ``job.json``, ``summary.csv``, the sweep's failure record, the folder's lock -- never by simulating:

- where it is, when it started and ended, its status (``complete``, ``partial k/n``, ``failed`` with its
  error, ``running`` while a writer holds its lock), the package version, code version, git commit and
  dirty flag, and the configuration's identity hash;
- every config field whose value differs among the listed jobs, by its full dotted name (``mode.name``,
  ``learn.alpha``, ``scenario.n_robots``), and the number of episodes;
- each metric's mean with its 95% interval (``waste_pct`` ``[waste_pct_low, waste_pct_high]``).

``--where KEY=VALUE`` (also ``KEY!=V``, ``KEY<V``, ``KEY>V``, ``KEY=A,B``; repeatable: all must hold),
``--sort KEY`` (``--sort=-KEY`` descending), ``--columns K1,K2``, ``--format table|csv|json|markdown`` (a table
on a terminal, CSV otherwise). ``museum-runs diff A B`` compares two jobs (folders) or two selections
(``KEY=VALUE[;KEY=VALUE]``): the config fields that differ, and each metric's difference with its 95%
interval and test, paired on the episodes both ran (the same seed and index: the same scene), Welch's
otherwise. ``museum-runs export --mlflow URI [DIR ...]`` sends stored jobs to MLflow (``museum.jobs.tracking``),
each once. Standard library only for listing, so that it starts at once; ``diff`` uses numpy and scipy.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

from museum.files.stored import (
    JOB_METRICS,
    flat_config,
    job_config,
    number,
    read_json,
    same_value,
    summary_rows,
    value_text,
)

METRICS = JOB_METRICS
JOB_COLUMNS = ("job", "status", "started", "finished", "episodes", "version", "code", "git_commit",
               "git_dirty", "config_hash")  # fmt: skip
"""the columns every listing starts with (``--columns`` chooses others)"""
SKIP_DIRS = {"episodes", ".hydra", ".museum_failures", ".submitit"}
"""folders inside a job or sweep that are never job dirs themselves"""
T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042)  # fmt: skip
"""Student's t at 0.975 for 1-30 degrees of freedom (beyond: the normal 1.96 is within 2%)"""


class CatalogError(ValueError):
    """A bad argument of the catalog; the message names it and what is allowed."""


# --- finding and reading jobs ----------------------------------------------------------------------------


def job_dirs(dirs: Iterable[Path]) -> list[Path]:
    """Every job dir under ``dirs`` (or given itself), sorted, each once: a folder with ``episodes/`` or
    Hydra's ``.hydra/`` (a folder holding only a copy of job.json, as MLflow's artifacts do, is none)."""
    found: set[str] = set()
    for top in map(str, dirs):
        for root, subdirs, _files in os.walk(top):
            if "episodes" in subdirs or ".hydra" in subdirs:  # a copy of job.json alone is no job (MLflow's)
                found.add(os.path.abspath(root))
            subdirs[:] = [d for d in subdirs if d not in SKIP_DIRS]
    return [Path(p) for p in sorted(found)]


def _locked(job: Path | str) -> bool:
    """A writer holds the job dir's lock right now (``museum.files.folder_lock``)."""
    import fcntl

    try:
        fd = os.open(os.path.join(job, ".museum.lock"), os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)
    return False


def mean_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean and 95% t interval; the interval is NaN below 2 values."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = sum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = (T_975[n - 2] if n - 1 <= len(T_975) else 1.96) * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def _status(job: Path, info: dict, episodes: int, planned: int | None) -> tuple[str, str]:
    """(status, error) of a job from what is stored."""
    if _locked(job):
        return "running", ""
    failure = read_json(job.parent / ".museum_failures" / f"{job.name}.json")
    if failure.get("status") == "failed":
        return "failed", str(failure.get("error", ""))
    status = info.get("status")
    if status == "complete" and planned is not None and episodes >= planned:
        return "complete", ""
    if status == "interrupted":
        done = info.get("complete", episodes)
        return f"partial {done}/{planned}", str(info.get("error", ""))
    logs = len(list((job / "episodes").glob("ep_*.mcap"))) if (job / "episodes").is_dir() else 0
    if not info:
        return (
            f"partial {logs}/{planned if planned is not None else '?'}",
            "no job.json: the job did not finish",
        )
    return f"partial {episodes}/{planned}", ""


def read_job(job: Path) -> dict:
    """One catalog row: where, when, status, code, the config by dotted name, each metric's mean and
    interval (``<metric>``, ``<metric>_low``, ``<metric>_high``)."""
    info = read_json(job / "job.json")
    config = flat_config(job_config(job, info))
    rows = summary_rows(job)
    planned = info.get("planned", config.get("episodes"))
    planned = int(planned) if isinstance(planned, int | float) else None
    status, error = _status(job, info, len(rows), planned)
    out = {"job": str(job), "status": status, "error": error, "started": info.get("started", ""),
           "finished": info.get("finished", ""), "episodes": len(rows)}  # fmt: skip
    for key in ("version", "code", "git_commit", "git_dirty", "config_hash"):
        out[key] = info.get(key, "")
    if not out["code"] and rows:
        out["code"] = rows[0].get("code", "")
    for metric in METRICS:
        values = [v for v in (number(r.get(metric)) for r in rows) if v is not None]
        if values:
            out[metric], out[f"{metric}_low"], out[f"{metric}_high"] = mean_interval(values)
    out["config"] = config
    return out


CACHE = ".museum_runs.json"
"""the catalog's cache in each folder it lists: every job's row, by the state of the files it was read from"""
CACHE_VERSION = 1
INPUTS = ("job.json", "summary.csv", ".museum.lock")


def _stamp(job: str) -> list:
    """What a job's row was read from, as the file system has it: each input's inode, size, modification and
    change times. A file rewritten or swapped changes its change time, which no tool can set back."""
    failures = os.path.join(os.path.dirname(job), ".museum_failures")
    out: list = [os.stat(failures).st_mtime_ns if os.path.isdir(failures) else 0]
    for name in INPUTS:
        try:
            st = os.stat(os.path.join(job, name))
            out.append([st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns])
        except OSError:
            out.append(None)
    return out


def _read_cache(path: Path) -> tuple[list[str], dict]:
    content = read_json(path)
    if content.get("version") != CACHE_VERSION or not isinstance(content.get("fields"), list):
        return [], {}
    return content["fields"], content.get("jobs", {})


MISSING = "(absent)"
"""the value of a config field a job does not have"""


def catalog(dirs: Iterable[Path]) -> list[dict]:
    """Every job under ``dirs`` as a catalog row (``read_job``), its config fields merged in by name (and
    in ``_values``, aligned to ``_fields``, for ``varying_fields``). Rows of jobs whose files are as they
    were come from each folder's cache (``CACHE``); a job being written (its lock held) is read again."""
    jobs = []
    for top in dirs:
        cache_path = Path(top) / CACHE if Path(top).is_dir() else None
        fields, cached = _read_cache(cache_path) if cache_path else ([], {})
        read: list[tuple[str, list, dict, dict, list | None]] = []  # (path, stamp, row, config, values)
        changed = False
        for job in job_dirs([top]):
            path = str(job)
            stamp = _stamp(path)
            hit = cached.get(path)
            if isinstance(hit, list) and len(hit) == 3 and hit[0] == stamp and not _locked(job):
                row, values = hit[1], hit[2]
                config = dict(zip(fields, values, strict=False))
            else:
                row = read_job(job)
                config, values = row.pop("config"), None
                changed = True
            read.append((path, stamp, row, config, values))
        every = sorted({name for *_, config, _ in read for name in config}) if changed else fields
        for _, _, row, config, values in read:
            if values is None or every is not fields:
                values = [config.get(name, MISSING) for name in every]
            jobs.append({**config, **row, "_fields": every, "_values": values})
        if cache_path is not None and (changed or len(read) != len(cached)):
            content = {"version": CACHE_VERSION, "fields": every,
                       "jobs": {p: [stamp, row, job["_values"]] for (p, stamp, row, _, _), job in
                                zip(read, jobs[len(jobs) - len(read):], strict=True)}}  # fmt: skip
            try:
                from museum.files.written import write_recorded

                write_recorded(cache_path, json.dumps(content))
            except OSError:
                pass  # a folder the catalog cannot write: it lists all the same, uncached
    return jobs


def varying_fields(jobs: list[dict]) -> list[str]:
    """The config fields whose value differs among ``jobs`` (a field some jobs lack counts as differing)."""
    ignored = {"progress", "workers", "resume"}  # how a job ran, not what it is
    by_fields: dict[int, tuple[list[str], list[list]]] = {}
    for job in jobs:  # jobs listed from one folder share one field list
        by_fields.setdefault(id(job["_fields"]), (job["_fields"], []))[1].append(job["_values"])
    names = sorted({n for fields, _ in by_fields.values() for n in fields})
    if len(by_fields) > 1:  # several folders: align every job to the union of their fields
        merged = [
            [dict(zip(f, v, strict=True)).get(n, MISSING) for n in names]
            for f, vs in by_fields.values()
            for v in vs
        ]
    else:
        merged = next(iter(by_fields.values()))[1] if by_fields else []
    out = []
    for name, column in zip(names, zip(*merged, strict=True), strict=False):
        if name in ignored:
            continue
        distinct = set(column)  # equal values of different types (1, 1.0, True) are one here ...
        if len(distinct) > 1 or (not isinstance(column[0], str) and len({type(v) for v in column}) > 1):
            out.append(name)  # ... and told apart by their types
    return out


# --- selecting, sorting, printing -----------------------------------------------------------------------

OPERATORS = ("!=", "<=", ">=", "=", "<", ">")


def parse_where(text: str) -> tuple[str, str, list[str]]:
    """``KEY=V``, ``KEY!=V``, ``KEY<V``, ``KEY>V``, ``KEY<=V``, ``KEY>=V``, ``KEY=A,B`` as (key, op, values)."""
    for op in OPERATORS:
        key, found, value = text.partition(op)
        if found and key.strip():
            values = value.split(",") if op in ("=", "!=") else [value]
            return key.strip(), op, [v.strip() for v in values]
    raise CatalogError(f"--where {text!r} is not a condition; write KEY=VALUE, KEY!=VALUE, KEY<VALUE, "
                       "KEY>VALUE or KEY=A,B (KEY a dotted config field or a metric).")  # fmt: skip


def _matches(job: dict, key: str, op: str, values: list[str]) -> bool:
    if key not in job:
        return op == "!="
    have = job[key]
    if op in ("=", "!="):
        hit = any(same_value(have, v) for v in values)
        return hit if op == "=" else not hit
    left, right = number(have) if not isinstance(have, bool) else None, number(values[0])
    if left is None or right is None:
        raise CatalogError(f"--where {key}{op}{values[0]}: {key} is {have!r}, not a number; <, >, <= and >= "
                           "compare numbers.")  # fmt: skip
    return {"<": left < right, ">": left > right, "<=": left <= right, ">=": left >= right}[op]


def select(jobs: list[dict], where: list[str]) -> list[dict]:
    conditions = [parse_where(w) for w in where]
    known = {k for job in jobs for k in job}
    for key, _, _ in conditions:
        if jobs and key not in known:
            raise CatalogError(f"--where {key}: no listed job has a field {key!r}; fields are the dotted config "
                               f"names (e.g. learn.alpha, mode.name) and {', '.join(JOB_COLUMNS[1:3] + METRICS[:2])}.")  # fmt: skip
    return [job for job in jobs if all(_matches(job, *c) for c in conditions)]


def sort_jobs(jobs: list[dict], key: str | None) -> list[dict]:
    if not key:
        return jobs
    descending, key = key.startswith("-"), key.lstrip("-")
    if jobs and all(key not in job for job in jobs):
        raise CatalogError(f"--sort {key}: no listed job has a field {key!r}.")

    def rank(job: dict):
        value = job.get(key)
        as_number = number(value) if not isinstance(value, bool) else None
        return (
            value is None,
            as_number is None,
            as_number if as_number is not None else 0.0,
            value_text(value),
        )

    return sorted(jobs, key=rank, reverse=descending)


def columns_of(jobs: list[dict], chosen: str | None) -> list[str]:
    if chosen:
        return [c.strip() for c in chosen.split(",") if c.strip()]
    metrics = [m for m in METRICS if any(m in job for job in jobs)]
    return [*JOB_COLUMNS, *varying_fields(jobs), *metrics]


def _cell(job: dict, column: str, pretty: bool) -> str:
    value = job.get(column)
    if column in METRICS and value is not None:
        low, high = job.get(f"{column}_low"), job.get(f"{column}_high")
        if not pretty:
            return f"{value:.6g}"
        if low is None or math.isnan(low):
            return f"{value:.3g}"
        return f"{value:.3g} [{low:.3g}, {high:.3g}]"
    if column == "status" and job.get("error") and job["status"].startswith("failed") and pretty:
        return f"failed: {job['error'][:60]}"
    if column == "git_commit" and pretty and value:
        return str(value)[:10]
    if isinstance(value, float):
        return f"{value:.6g}"
    return "" if value is None else value_text(value)


def _bound(value) -> str:
    return "" if value is None or math.isnan(value) else f"{value:.6g}"


def render(jobs: list[dict], columns: list[str], fmt: str) -> str:
    """The listing in one of ``FORMATS``."""
    if fmt == "json":
        keep = [*columns, *(f"{m}_{e}" for m in columns if m in METRICS for e in ("low", "high")), "error"]
        listed = [{c: job[c] for c in keep if c in job and (c != "error" or job[c])} for job in jobs]
        return json.dumps(listed, indent=1) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        out = csv.writer(buf)
        header = []
        for c in columns:
            header += [c, f"{c}_low", f"{c}_high"] if c in METRICS else [c]
        out.writerow(header)
        for job in jobs:
            line = []
            for c in columns:
                line.append(_cell(job, c, False))
                if c in METRICS:
                    line += [_bound(job.get(f"{c}_{e}")) for e in ("low", "high")]
            out.writerow(line)
        return buf.getvalue()
    cells = [[_cell(job, c, True) for c in columns] for job in jobs]
    if fmt == "markdown":
        esc = lambda t: t.replace("|", "\\|").replace("\n", " ")  # noqa: E731
        lines = ["| " + " | ".join(map(esc, columns)) + " |", "|" + "---|" * len(columns)]
        lines += ["| " + " | ".join(map(esc, row)) + " |" for row in cells]
        return "\n".join(lines) + "\n"
    widths = [
        max(len(c), *(len(row[k]) for row in cells)) if cells else len(c) for k, c in enumerate(columns)
    ]
    lines = ["  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)).rstrip()]
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip() for row in cells]
    return "\n".join(lines) + f"\n({len(jobs)} jobs)\n"


FORMATS = ("table", "csv", "json", "markdown")


# --- diff -----------------------------------------------------------------------------------------------


def _side(text: str, dirs: list[Path]) -> tuple[str, list[dict]]:
    """The jobs one side of a diff names: a job folder, or a selection ``KEY=V[;KEY=V]`` among ``dirs``."""
    path = Path(text)
    if path.is_dir():
        jobs = catalog([path])
        if not jobs:
            raise CatalogError(f"{text} holds no job (no episodes/ or .hydra/ below it).")
        return text, jobs
    if not any(op in text for op in OPERATORS):
        raise CatalogError(
            f"{text!r} is neither a folder nor a selection; give a job folder or KEY=VALUE[;KEY=VALUE]."
        )
    jobs = select(catalog(dirs), text.split(";"))
    if not jobs:
        raise CatalogError(f"no job under {', '.join(map(str, dirs))} matches {text!r}.")
    return text, jobs


def _episodes(jobs: list[dict]) -> dict[tuple[str, str], dict]:
    """Every episode of the jobs, by (seed, episode index): a copy of one episode counts once."""
    out: dict[tuple[str, str], dict] = {}
    for job in jobs:
        for row in summary_rows(Path(job["job"])):
            out.setdefault((str(row.get("seed")), str(row.get("episode"))), row)
    return out


def diff(a_text: str, b_text: str, dirs: list[Path]) -> str:
    """The config fields that differ between two jobs or selections, and each metric's difference (A - B)
    with its 95% interval and test."""
    import numpy as np
    from scipy.stats import t as student_t

    from museum.analysis.stats import paired_t_test, welch_t_test

    (a_name, a_jobs), (b_name, b_jobs) = _side(a_text, dirs), _side(b_text, dirs)
    lines = [
        f"A: {a_name} ({len(a_jobs)} job(s))",
        f"B: {b_name} ({len(b_jobs)} job(s))",
        "",
        "config fields that differ:",
    ]
    fields = sorted(
        {n for job in a_jobs + b_jobs for n in job["_fields"]} - {"progress", "workers", "resume"}
    )
    value = lambda jobs, n: ", ".join(sorted({value_text(j.get(n)) for j in jobs}))  # noqa: E731
    changed = [n for n in fields if value(a_jobs, n) != value(b_jobs, n)]
    lines += [f"  {n}: {value(a_jobs, n)} -> {value(b_jobs, n)}" for n in changed] or ["  none"]
    a_eps, b_eps = _episodes(a_jobs), _episodes(b_jobs)
    common = sorted(set(a_eps) & set(b_eps))
    paired = len(common) >= 2 and len(common) == len(a_eps) == len(b_eps)
    how = f"paired on the {len(common)} episodes both ran, by seed and index" if paired else "Welch's t-test"
    lines += ["", f"metrics, A - B, 95% interval ({how}):"]
    for metric in METRICS:
        a = np.array([v for v in (number(r.get(metric)) for r in a_eps.values()) if v is not None])
        b = np.array([v for v in (number(r.get(metric)) for r in b_eps.values()) if v is not None])
        if len(a) < 2 or len(b) < 2:
            continue
        if paired:
            d = np.array([number(a_eps[k].get(metric)) - number(b_eps[k].get(metric)) for k in common])
            mean, se, df = d.mean(), d.std(ddof=1) / np.sqrt(len(d)), len(d) - 1
            p = (
                paired_t_test(
                    [number(a_eps[k].get(metric)) for k in common],
                    [number(b_eps[k].get(metric)) for k in common],
                )
                if se > 0
                else float("nan")
            )
        else:
            va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
            mean, se = a.mean() - b.mean(), math.sqrt(va + vb)
            df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1)) if se > 0 else 1.0
            p = welch_t_test(a, b) if se > 0 else float("nan")
        half = float(student_t.ppf(0.975, df)) * se
        lines.append(f"  {metric}: {a.mean():.4g} - {b.mean():.4g} = {mean:+.4g} [{mean - half:+.4g}, {mean + half:+.4g}], "
                     f"p = {p:.3g} (n = {len(a)}, {len(b)})")  # fmt: skip
    return "\n".join(lines) + "\n"


# --- the command line -----------------------------------------------------------------------------------


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="museum-runs", description="List, filter and compare the stored jobs.")
    ap.add_argument("dirs", nargs="*", type=Path, help="folders to look in (default: outputs/)")
    ap.add_argument(
        "--where", action="append", default=[], help="KEY=V, KEY!=V, KEY<V, KEY>V, KEY=A,B (repeatable)"
    )
    ap.add_argument("--sort", help="the field to sort by (--sort=-FIELD: descending)")
    ap.add_argument("--columns", help="the columns to show, comma-separated")
    ap.add_argument("--format", choices=FORMATS, help="table on a terminal, csv otherwise")
    return ap


def diff_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="museum-runs diff", description="Compare two jobs or selections.")
    ap.add_argument("a", help="a job folder, or a selection KEY=V[;KEY=V]")
    ap.add_argument("b", help="a job folder, or a selection KEY=V[;KEY=V]")
    ap.add_argument("--in", dest="dirs", action="append", type=Path, default=[],
                    help="where selections look (repeatable; default: outputs/)")  # fmt: skip
    return ap


def export_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="museum-runs export", description="Send stored jobs to an MLflow tracker."
    )
    ap.add_argument("dirs", nargs="*", type=Path, help="folders to look in (default: outputs/)")
    ap.add_argument(
        "--mlflow", required=True, metavar="URI", help="the tracking URI (sqlite:///PATH or http://HOST:PORT)"
    )
    ap.add_argument("--experiment", default="museum", help="the MLflow experiment (default: museum)")
    return ap


def export(dirs: list[Path], uri: str, experiment: str) -> str:
    """Send every stored job under ``dirs`` to MLflow (``museum.jobs.tracking``): one run per job, nested under
    its sweep's run; a job sent before is updated, never sent twice."""
    from museum.jobs.tracking import Tracker, TrackingError

    try:
        tracker = Tracker(uri, experiment)
    except TrackingError as err:
        raise CatalogError(str(err)) from None
    sent, skipped, parents = 0, [], {}
    for job in job_dirs(dirs):
        if _locked(job):
            skipped.append(f"{job} (running)")
            continue
        info = read_json(job / "job.json")
        failure = read_json(job.parent / ".museum_failures" / f"{job.name}.json")
        status, error = (None, "")
        if failure.get("status") == "failed":
            status, error = "FAILED", str(failure.get("error", ""))
        elif not info:
            status, error = "KILLED", "no job.json: the job did not finish"
        parent = None
        if (job.parent / "multirun.yaml").is_file():
            if job.parent not in parents:
                parents[job.parent] = tracker.parent(job.parent, status="FINISHED")
            parent = parents[job.parent]
        tracker.sync_job(job, status=status, error=error, parent_id=parent)
        sent += 1
    lines = [
        f"exported {sent} job(s) to {tracker.uri} (experiment {experiment!r}; a job sent before is updated)"
    ]
    lines += [f"skipped {s}" for s in skipped]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["export"]:
            args = export_parser().parse_args(argv[1:])
            dirs = args.dirs or [Path("outputs")]
            missing = [d for d in dirs if not d.exists()]
            if missing:
                raise CatalogError(
                    f"{missing[0]} does not exist; give folders holding runs (default: outputs/)."
                )
            sys.stdout.write(export(dirs, args.mlflow, args.experiment))
            return 0
        if argv[:1] == ["diff"]:
            args = diff_parser().parse_args(argv[1:])
            sys.stdout.write(diff(args.a, args.b, args.dirs or [Path("outputs")]))
            return 0
        args = parser().parse_args(argv)
        dirs = args.dirs or [Path("outputs")]
        missing = [d for d in dirs if not d.exists()]
        if missing:
            raise CatalogError(f"{missing[0]} does not exist; give folders holding runs (default: outputs/).")
        jobs = sort_jobs(select(catalog(dirs), args.where), args.sort)
        fmt = args.format or ("table" if sys.stdout.isatty() else "csv")
        sys.stdout.write(render(jobs, columns_of(jobs, args.columns), fmt))
        return 0
    except CatalogError as err:
        print(f"museum-runs: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("museum-runs: stopped.", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `| head`
        return 0


def cli() -> None:
    """Console-script entry point (``museum-runs``)."""
    from museum.files.procs import stop_on_sigterm

    stop_on_sigterm()
    sys.exit(main())


if __name__ == "__main__":
    cli()
