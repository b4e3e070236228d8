"""What made a result: the code that decides an episode's numbers, and the checkout it ran from.

An episode's identity is its configuration (``museum.config.identity``, which holds the seed), the code
that ran it (``code_version``) and its index (``episode_key``). The job's resume, the report, and the run
catalog all compare episodes by this one key, so a copied episode counts once and episodes of other code
are never silently pooled.

The code is the package version and a digest of the sources that decide results (``RESULT_SOURCES``: the
model and its metrics), taken over their syntax trees without docstrings, so that a comment, a docstring
or reformatting does not make old logs "other code", while any change to what runs does. Standard library
only: cheap to import.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import subprocess
from pathlib import Path

RESULT_SOURCES = (
    "config.py",
    "model/episode.py",
    "model/kernel.py",
    "model/kernel_data.py",
    "model/metrics.py",
    "model/pcg64.py",
    "model/states.py",
    "model/ziggurat.py",
)
"""the files of ``museum`` (paths inside the package) whose code decides an episode's log and metrics (the configuration's
defaults and checks, the episode's set-up, the compiled model, its random draws, learning states and
metrics)"""

UNKNOWN_CODE = "unknown"
"""the code version of a log written before logs recorded it"""


def _is_text(statement: ast.stmt) -> bool:
    return (
        isinstance(statement, ast.Expr)
        and isinstance(statement.value, ast.Constant)
        and isinstance(statement.value.value, str)
    )


def _without_docstrings(tree: ast.AST) -> ast.AST:
    """The tree less every statement that is a bare string: docstrings of modules, classes and functions,
    and the attribute docstrings written under an assignment -- text, not code."""
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            node.body = [s for s in body if not _is_text(s)] or [ast.Pass()]
    return tree


def source_digest(source: str) -> str:
    """A digest of what a Python source does: its syntax tree without docstrings, comments or layout."""
    tree = _without_docstrings(ast.parse(source))
    return hashlib.sha256(ast.dump(tree, annotate_fields=False).encode()).hexdigest()


@functools.cache
def code_digest() -> str:
    """12 hex digits naming the code of ``RESULT_SOURCES`` as it is now."""
    here = Path(__file__).resolve().parent.parent  # the museum package
    digest = hashlib.sha256()
    for name in RESULT_SOURCES:
        digest.update(name.encode() + b"\0" + source_digest((here / name).read_text()).encode() + b"\0")
    return digest.hexdigest()[:12]


def code_version() -> str:
    """The code that runs an episode now: ``<package version>+<code digest>`` (e.g. ``0.1.0+3f2a9c01d4e7``)."""
    import museum

    return f"{museum.__version__}+{code_digest()}"


def episode_key(config_hash: str, code: str, episode: int) -> str:
    """The identity of one episode: its configuration (seed included), its code, its index. Two logs with
    the same key hold the same episode, whatever their folders: counted once."""
    return hashlib.sha256(f"{config_hash}\0{code}\0{int(episode)}".encode()).hexdigest()[:24]


@functools.cache
def git_state() -> dict[str, str]:
    """The git commit and whether the tree had uncommitted changes ("true"/"false"), only when museum runs
    from its own checkout -- not from a wheel, and never the commit of some other repository that happens
    to contain the installed package; empty strings otherwise."""
    out = {"git_commit": "", "git_dirty": ""}
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists() or not (root / "museum" / "model" / "kernel.py").is_file():
        return out
    try:
        run = lambda *cmd: subprocess.run(  # noqa: E731
            ["git", "-C", str(root), *cmd], capture_output=True, text=True, timeout=5
        ).stdout.strip()
        if Path(run("rev-parse", "--show-toplevel") or "/nonexistent").resolve() != root:
            return out
        out["git_commit"] = run("rev-parse", "HEAD")
        out["git_dirty"] = "true" if run("status", "--porcelain", "--untracked-files=no") else "false"
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def provenance() -> dict[str, str]:
    """What made a log, as its ``episode`` metadata records it: the package version, the code version and
    the checkout's git state."""
    import museum

    return {"version": museum.__version__, "code": code_version(), **git_state()}
