"""The package's layout is its architecture: each part imports only the parts below it, and no module
imports itself back through another (museum/__init__.py is the map)."""

import ast
import functools
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "museum"

MAY_IMPORT = {
    "museum.files": ("museum.files",),
    "museum.config": ("museum.model.states",),
    "museum.model": ("museum.model", "museum.config", "museum.files"),
    "museum.logs": ("museum.logs", "museum.model", "museum.config", "museum.files"),
    "museum.env": ("museum.model", "museum.config", "museum.files"),
    "museum.policies": (),
}
"""each lower part of museum, and the parts of museum it may import (at the top of a module or inside a
function alike); ``museum.jobs``, the entry points and the analysis are the top, free to import any"""


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@functools.cache
def sources(with_links: bool = False) -> dict[str, Path]:
    """Every module of the package (generated code aside); of the package proper unless ``with_links``: the
    analysis and the pipelines (the repository's ``analysis/`` and ``pipelines/``) are its top, free to
    import any part."""
    paths = list(PACKAGE.rglob("*.py"))  # which does not follow the links
    if with_links:
        paths += [*(PACKAGE / "analysis").glob("*.py"), *(PACKAGE / "pipelines").glob("*.py")]
    return {module_name(path): path for path in sorted(paths) if not path.name.endswith("_pb2.py")}


def imported(path: Path, top_level_only: bool = False) -> set[str]:
    """The museum modules ``path`` imports: ``import museum.x``, ``from museum.x import y`` (y a module of
    museum.x when it is one) and ``from museum import y``."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name.split(".")[0] == "museum"}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "museum":
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                names.add(sub if sub in sources(with_links=True) else node.module)
    return names - {"museum"}


def part_of(module: str) -> str | None:
    return next((part for part in MAY_IMPORT if module == part or module.startswith(part + ".")), None)


def allowed(importer: str, module: str) -> bool:
    part = part_of(importer)
    return part is None or any(module == a or module.startswith(a + ".") for a in MAY_IMPORT[part])


@pytest.mark.parametrize("module", [m for m in sources() if part_of(m)])
def test_each_part_imports_only_the_parts_below_it(module):
    wrong = sorted(m for m in imported(sources()[module]) if not allowed(module, m))
    assert not wrong, f"{module} imports {wrong}; {part_of(module)} may import {MAY_IMPORT[part_of(module)]}"


def test_no_module_imports_itself_back_at_import_time():
    every = sources(with_links=True)
    graph = {m: imported(p, top_level_only=True) & set(every) for m, p in every.items()}
    assert any(m.startswith("museum.analysis.") for m in graph) and any(
        m.startswith("museum.pipelines.") for m in graph
    )
    state: dict[str, str] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = "open"
        for n in sorted(graph[m]):
            assert state.get(n) != "open", f"import cycle: {' -> '.join([*path, m, n])}"
            if n not in state:
                visit(n, [*path, m])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [])


def test_every_part_says_what_it_owns_and_may_import():
    for part in ("museum.model", "museum.files", "museum.logs", "museum.jobs"):
        doc = ast.get_docstring(ast.parse(sources()[part].read_text())) or ""
        assert "import" in doc and len(doc.split()) > 30, part
