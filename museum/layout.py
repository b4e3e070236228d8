"""Where a job keeps its files (one home for the names; light to import)."""

from __future__ import annotations

import re
from pathlib import Path

EPISODES = "episodes"
EPISODE_FILE = re.compile(r"^ep_(\d+)\.mcap$")
"""an episode log's file name; its .rrd view has the same stem"""


def episode_path(job_dir: str | Path, k: int) -> Path:
    """Where episode k's log lives."""
    return Path(job_dir) / EPISODES / f"ep_{k:03d}.mcap"


REPORT_FILES = (
    r"episodes\.(csv|parquet)",
    r"fig\w+\.png",
    r"report\.(md|html)",
    r"claims\.md",
    r"\.museum_report_cache\.json",
)
"""every file ``analysis.report`` writes into its --out folder, as patterns (``pipelines.paper --fresh``
deletes only these there)"""
