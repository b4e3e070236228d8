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
