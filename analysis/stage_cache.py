"""The report's stage results, kept in its --out folder and reused while their inputs stay the same.

A stage's key is a digest of what its result depends on: the code (``code_digest``: the sources of
``analysis`` and ``museum``, the model presets in ``conf/model``, the versions of the libraries that draw
and test) and its input rows, in order (``rows_key``: each row's ``row_digest``, a digest of its content
made when the log was read). A changed log, code or preset changes the key, and the stage runs again.
The cache file holds only the entries of the last report, so it never grows.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

CACHE_FILE = ".museum_report_cache.json"
CACHE_VERSION = 2
LIBRARIES = ("numpy", "pandas", "scipy", "matplotlib")


@functools.cache
def code_digest() -> str:
    """A digest of everything beside the rows that a stage's result depends on."""
    from importlib.metadata import PackageNotFoundError, version

    import museum
    from museum.config import CONF_DIR

    digest = hashlib.sha256()
    root = Path(museum.__file__).parent  # museum/analysis is a link in a checkout, a folder in a wheel
    found = {f.resolve(): f.relative_to(root) for d in (root, root / "analysis") for f in d.rglob("*.py")}
    files = [f for f, _ in sorted(found.items(), key=lambda item: str(item[1]))] + sorted(
        (CONF_DIR / "model").glob("*.yaml")
    )
    for f in files:
        digest.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    for name in LIBRARIES:
        try:
            digest.update(f"{name}={version(name)}".encode())
        except PackageNotFoundError:
            digest.update(f"{name}=absent".encode())
    return digest.hexdigest()


def rows_key(stage: str, *inputs: pd.DataFrame | str) -> str:
    """The key of a stage: its name, the code, and its inputs (frames by their rows' digests in order,
    strings as they are)."""
    digest = hashlib.sha256(f"{CACHE_VERSION}\0{stage}\0{code_digest()}".encode())
    for item in inputs:
        if isinstance(item, pd.DataFrame):
            rows = item["row_digest"].tolist() if "row_digest" in item else []
            digest.update(
                f"\0frame {len(item)} {list(item.columns)}\0".encode() + "\n".join(map(str, rows)).encode()
            )
        else:
            digest.update(f"\0{item}".encode())
    return digest.hexdigest()


def _check(key: str, value: Any) -> str:
    """A digest of an entry's key and value as stored: an entry edited after it was written fails it."""
    return hashlib.sha256(key.encode() + b"\0" + json.dumps(value, sort_keys=True).encode()).hexdigest()[:32]


class StageCache:
    """The stage results of one report folder: ``get`` a result by stage and key, ``put`` a new one,
    ``save`` keeps exactly the entries this report used. Anything unreadable in the file is ignored."""

    def __init__(self, out: Path) -> None:
        self.path = out / CACHE_FILE
        try:
            content = json.loads(self.path.read_text())
        except (OSError, ValueError):
            content = {}
        ok = isinstance(content, dict) and content.get("version") == CACHE_VERSION
        entries = content.get("entries") if ok else None
        self._old: dict = entries if isinstance(entries, dict) else {}
        self._new: dict[str, dict] = {}
        self.hits: list[str] = []
        self.failed: list[str] = []
        """the stages whose entry matched its key but not its check (edited by hand, or damaged)"""

    def get(self, stage: str, key: str, valid: Callable[[Any], bool] | None = None) -> tuple[bool, Any]:
        """(True, result) when the folder holds ``stage``'s result for ``key`` (and ``valid(result)``, when
        given, is true); else (False, None)."""
        entry = self._old.get(stage)
        ok = isinstance(entry, dict) and entry.get("key") == key and "value" in entry
        if ok and entry.get("check") != _check(key, entry["value"]):
            self.failed.append(stage)  # altered since it was written: made again
            return False, None
        if ok and (valid is None or valid(entry["value"])):
            self._new[stage] = entry
            self.hits.append(stage)
            return True, entry["value"]
        return False, None

    def put(self, stage: str, key: str, value: Any) -> None:
        self._new[stage] = {"key": key, "value": value, "check": _check(key, value)}

    def content(self) -> bytes:
        """The cache file holding exactly the entries this report used (written with the report's files)."""
        return json.dumps({"version": CACHE_VERSION, "entries": self._new}).encode()


def png_digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_file(path: Path) -> bytes | None:
    """A file's bytes; None when it cannot be read (absent, a directory, no permission)."""
    try:
        return path.read_bytes()
    except OSError:
        return None
