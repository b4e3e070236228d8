"""Reading what a job stored -- ``job.json``, ``summary.csv``, Hydra's ``.hydra/config.yaml`` -- as plain
data, for the run catalog (``analysis.runs``) and the tracker (``museum.jobs.tracking``), which read the same
files. Standard library only (and PyYAML for Hydra's file, where there is no job.json)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path


def read_json(path: Path) -> dict:
    """A JSON object from a file; {} when it is absent, unreadable or not an object."""
    try:
        value = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def hydra_config(job: Path) -> dict:
    """The config Hydra stored for a job (a job that has no job.json yet: running, or failed early)."""
    try:
        import yaml

        tree = yaml.safe_load((Path(job) / ".hydra" / "config.yaml").read_text())
    except Exception:  # no such file, or not YAML: a job without a config
        return {}
    return tree if isinstance(tree, dict) else {}


def job_config(job: Path, info: dict) -> dict:
    """A job's config tree: job.json's (``info``), else Hydra's."""
    return info["config"] if isinstance(info.get("config"), dict) else hydra_config(job)


def flat_config(tree: dict, prefix: str = "") -> dict:
    """A config tree as ``{dotted.name: value}``; lists as JSON text, so that they compare and print."""
    out: dict = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flat_config(value, f"{name}."))
        else:
            out[name] = json.dumps(value) if isinstance(value, list) else value
    return out


def summary_rows(job: Path) -> list[dict]:
    """The rows of a job's summary.csv (one per episode) as text; [] when it has none."""
    try:
        with open(Path(job) / "summary.csv", newline="") as f:
            return list(csv.DictReader(f))
    except OSError:
        return []


def number(text) -> float | None:
    """A finite number from a cell of summary.csv, or None."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


JOB_METRICS = ("track_pct", "waste_pct", "tracked_targets", "busy_robots", "weight_diff_level")
"""the metrics a job is summarised by, as its episode rows name them (the run catalog, MLflow): every
episode metric (``museum.model.metrics.METRIC_NAMES``, which imports numpy: the catalog starts without it;
tests/test_registry.py holds the two equal) and the learned weight difference"""


def value_text(value) -> str:
    """A config value as a user writes it on the command line: true/false, null, a list as JSON."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    return json.dumps(value) if isinstance(value, list) else str(value)


def same_value(value, text: str) -> bool:
    """``text`` (from a command line: ``--where``, ``--baseline``) names ``value``: the same text, any case,
    or the same number (``0.5`` and ``.5``; never a bool as a number)."""
    if value_text(value).lower() == text.strip().lower():
        return True
    a, b = number(value) if not isinstance(value, bool) else None, number(text)
    return a is not None and b is not None and a == b
