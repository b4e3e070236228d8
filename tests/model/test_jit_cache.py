"""numba's cache follows the values compiled code reads from other modules (museum.model.jit_cache)."""

import subprocess
import sys
from pathlib import Path

import pytest

CODES = "MODE_CODE = {code}\n"
COMPILED = """
from numba import njit
from codes import MODE_CODE

@njit(cache=True)
def mode_code():
    return MODE_CODE

if {guarded}:
    from museum.model.jit_cache import flush_if_changed
    flush_if_changed(globals())
"""


def _run(folder: Path, code: str = "print(compiled.mode_code())") -> str:
    done = subprocess.run(
        [sys.executable, "-c", f"import compiled; {code}"],
        cwd=folder, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def _cache_folder(folder: Path) -> Path:
    """Where numba keeps the cache of ``folder``'s compiled module: __pycache__ beside it, or below
    NUMBA_CACHE_DIR when that is set (numba's own answer, not a guess)."""
    return Path(_run(folder, "print(compiled.mode_code._cache.cache_path)"))


@pytest.fixture(params=["beside the source", "NUMBA_CACHE_DIR"])
def cache_place(request, tmp_path, monkeypatch):
    """Each test of the flush runs with numba's cache in __pycache__ and in a NUMBA_CACHE_DIR of its own."""
    if request.param == "NUMBA_CACHE_DIR":
        monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba_cache"))
    else:
        monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    return request.param


def _module_pair(folder: Path, guarded: bool) -> None:
    folder.mkdir()
    (folder / "codes.py").write_text(CODES.format(code=1))
    (folder / "compiled.py").write_text(COMPILED.format(guarded=guarded))


def test_a_value_changed_in_another_module_reaches_the_cached_compiled_code(tmp_path, cache_place):
    """The kernel reads mode codes and layout sizes from museum.config and museum.model.kernel_data; numba
    caches by the kernel's own file. Unguarded, the cached code keeps the old value (the hazard); guarded
    by flush_if_changed, it is compiled again with the new one, and a second run loads the cache."""
    bare, guarded = tmp_path / "bare", tmp_path / "guarded"
    _module_pair(bare, guarded=False)
    _module_pair(guarded, guarded=True)
    for folder in (bare, guarded):
        assert _run(folder) == "1"
        (folder / "codes.py").write_text(CODES.format(code=2))
    assert _run(bare) == "1"  # numba's own cache: stale
    assert _run(guarded) == "2"
    cache = _cache_folder(guarded)
    assert (cache_place == "NUMBA_CACHE_DIR") == str(cache).startswith(str(tmp_path / "numba_cache"))
    stamps = list(cache.glob("compiled.values.*.sha256"))
    assert len(stamps) == 1
    before = {p.name: p.stat().st_mtime_ns for p in cache.glob("compiled.*.nb*")}
    assert before and _run(guarded) == "2"
    after = {p.name: p.stat().st_mtime_ns for p in cache.glob("compiled.*.nb*")}
    assert after == before  # unchanged values: nothing flushed, nothing compiled again


def test_the_kernel_flushes_its_cache_on_a_changed_value():
    """The kernel module is guarded (the call is at its end, after every compiled function)."""
    from museum.model import jit_cache, kernel

    found = jit_cache.dispatchers(vars(kernel))
    assert kernel.run_kernel in found and kernel.env_step in found and kernel.observe in found
    assert "BODIES_PER_CELL" in jit_cache.frozen_values(vars(kernel))
    assert "flush_if_changed(globals())" in Path(kernel.__file__).read_text().rstrip().splitlines()[-1]


HELPER = "def formula(x):\n    return x * {factor}\n"
USES_HELPER = """
from numba import njit
import helper

formula = njit(cache=True)(helper.formula)  # as the kernel compiles museum.model.states' functions

@njit(cache=True)
def mode_code():
    return formula(1)

from museum.model.jit_cache import flush_if_changed
flush_if_changed(globals())
"""


def test_code_changed_in_another_module_reaches_the_cached_compiled_code(tmp_path, cache_place):
    """The kernel compiles functions of museum.model.states into itself (the state formula's one home); numba
    keys the cache by the kernel's file, so an edit to states.py alone must still be compiled again."""
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "helper.py").write_text(HELPER.format(factor=3))
    (folder / "compiled.py").write_text(USES_HELPER)
    assert _run(folder) == "3"
    (folder / "helper.py").write_text(HELPER.format(factor=5))
    assert _run(folder) == "5"


LAYOUT = "SLOT = {slot}\n"
DRAWS = """
from numba import njit
from layout import SLOT

@njit(cache=True)
def slot_of(a):
    return a[SLOT]
"""
USES_DRAWS = """
import numpy as np
from numba import njit
from draws import slot_of  # as the kernel compiles museum.model.pcg64's draws, which read kernel_data's layout

@njit(cache=True)
def mode_code():
    return slot_of(np.arange(10, 20))

from museum.model.jit_cache import flush_if_changed
flush_if_changed(globals())
"""


def test_a_value_read_by_a_compiled_function_from_another_module_reaches_the_cached_code(
    tmp_path, cache_place
):
    """The kernel calls museum.model.pcg64's draws, which read the stream layout from museum.model.kernel_data: a change
    there changes neither the kernel's file nor pcg64's, and the kernel's cached code (which compiled the
    draws into itself) must still be compiled again."""
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "layout.py").write_text(LAYOUT.format(slot=1))
    (folder / "draws.py").write_text(DRAWS)
    (folder / "compiled.py").write_text(USES_DRAWS)
    assert _run(folder) == "11"
    (folder / "layout.py").write_text(LAYOUT.format(slot=2))
    assert _run(folder) == "12"


def test_the_ziggurat_tables_the_draws_read_are_part_of_the_cache_digest(monkeypatch):
    """museum.model.pcg64 reads museum.model.ziggurat's arrays, frozen into its compiled code: a changed table must
    change the digest, so that the cache is emptied and the draws compiled again."""
    import numpy as np

    from museum.model import jit_cache, pcg64

    assert {"ki_double", "wi_double", "fi_double"} <= set(jit_cache.frozen_values(vars(pcg64)))
    before = jit_cache.digest(vars(pcg64))
    edited = pcg64.wi_double.copy()
    edited[7] = np.nextafter(edited[7], 1.0)  # one ulp
    monkeypatch.setattr(pcg64, "wi_double", edited)
    assert jit_cache.digest(vars(pcg64)) != before


def test_the_vendored_ziggurat_tables_are_numpys():
    """The tables are numpy's: the first entries and the edge as ziggurat_constants.h prints them."""
    from museum.model import ziggurat

    assert ziggurat.KI_DOUBLE.shape == ziggurat.WI_DOUBLE.shape == ziggurat.FI_DOUBLE.shape == (256,)
    assert int(ziggurat.KI_DOUBLE[0]) == 0x000EF33D8025EF6A and ziggurat.FI_DOUBLE[0] == 1.0
    assert ziggurat.ZIGGURAT_NOR_R == 3.6541528853610087963519472518
    assert ziggurat.ZIGGURAT_NOR_INV_R == 0.27366123732975827203338247596


def test_a_first_compile_says_so_in_one_line_and_a_cached_run_says_nothing(tmp_path, cache_place):
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "layout.py").write_text(LAYOUT.format(slot=1))
    (folder / "draws.py").write_text(DRAWS)
    (folder / "compiled.py").write_text(USES_DRAWS)

    def stderr() -> str:
        done = subprocess.run([sys.executable, "-c", "import compiled; print(compiled.mode_code())"], cwd=folder,
                              capture_output=True, text=True, timeout=120)  # fmt: skip
        assert done.returncode == 0 and done.stdout.strip() == "11", done.stderr
        return done.stderr

    first = stderr()
    assert first.count("\n") == 1 and first.startswith(
        "museum: compiling the simulator for this machine, once"
    )
    assert stderr() == ""  # cached: silent
