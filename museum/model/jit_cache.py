"""How museum's code is compiled (``compiled``, ``entry_point``), and numba's on-disk cache, kept to the
values the compiled code was built with.

numba keys a cached function by its own source file (its mtime and size) and its bytecode. The module-level
values that function reads -- museum's mode and motion codes (their order is ``museum.config``'s), the
grid's bodies per cell and the metric slots (``museum.model.kernel_data``, ``museum.model.metrics``) -- are frozen into
the compiled code as constants, yet a change to them, made in another file, leaves the cached code as it
was: the kernel would go on running the old codes, silently. The same holds for code: the kernel compiles
``museum.model.states``' functions into itself, and an edit to states.py alone leaves the cache as it was; and for
the values those functions read (``museum.model.pcg64``'s draws read the stream layout of ``museum.model.kernel_data``).
``flush_if_changed`` gives each module a digest of those values and of the source files of its compiled
functions beside its cache, and empties the module's cache entries when the digest differs, so numba
compiles again.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np
from numba import njit

compiled = njit(cache=True, inline="always", _nrt=False, error_model="numpy")
"""How every function of the kernel (``museum.model.kernel``, ``museum.model.pcg64``) is compiled. Without reference
counting (``_nrt=False``): the loop passes NamedTuples of arrays to small functions, and numba would
otherwise increment and decrement every array of a tuple on every call, an atomic operation each -- 10x the
cost of the model itself (measured: 1782 vs 158 ns per step at 2 robots). Nothing here allocates, so
nothing needs counting."""
entry_point = njit(cache=True, _nrt=False, error_model="numpy")
"""How the loop's entry points (``run_kernel``, ``env_step``, ``observe``) are compiled: as ``compiled``,
but not inlined where another compiled function calls them, so that caller links their one compiled copy
instead of compiling it again (``env_step`` calls ``run_kernel`` and ``observe``: inlined, it compiled
the sensing a second time). So is the ziggurat's rare slow path (``museum.model.pcg64``), called from four draws."""

_PLAIN = (bool, int, float, str, type(None))


def _plain(value: object) -> bool:
    if isinstance(value, _PLAIN):
        return True
    if isinstance(value, np.ndarray):
        return (
            True  # a module-level table (museum.model.ziggurat's, read by museum.model.pcg64): frozen in too
        )
    return isinstance(value, tuple) and all(_plain(v) for v in value)


def _value_text(value: object) -> str:
    """A value as the digest reads it: an array by its dtype, shape and bytes (its repr elides)."""
    if isinstance(value, np.ndarray):
        return f"array({value.dtype}, {value.shape}, {value.tobytes().hex()})"
    return repr(value)


def frozen_values(namespace: dict) -> dict[str, object]:
    """The module-level plain values (numbers, strings, tuples of them, numpy arrays) a module's compiled
    functions may read, by name."""
    return {k: v for k, v in namespace.items() if not k.startswith("__") and _plain(v)}


def digest(namespace: dict) -> str:
    """A digest of what a module's compiled code is built from beyond numba's own key: its plain values and
    those of every module its compiled functions come from (``museum.model.pcg64``'s, which reads the stream layout
    of ``museum.model.kernel_data``, for the kernel), and the source of each of those files (``museum.model.states``)."""
    found = dispatchers(namespace)
    modules = {namespace["__name__"]: namespace}
    for d in found:
        modules.setdefault(d.py_func.__globals__.get("__name__"), d.py_func.__globals__)
    values = [
        (name, sorted((k, _value_text(v)) for k, v in frozen_values(g).items()))
        for name, g in sorted(modules.items(), key=lambda item: str(item[0]))
    ]
    h = hashlib.sha256(repr(values).encode())
    for source in sorted({Path(d.py_func.__code__.co_filename) for d in found}):
        h.update(source.name.encode() + b"\0")  # the name, not the path: an installed copy keeps its stamp
        try:
            h.update(source.read_bytes())
        except OSError:  # numba caches nothing without the source file either
            h.update(b"\0")
    return h.hexdigest()


def dispatchers(namespace: dict) -> list:
    """The cached numba functions of a module's namespace."""
    return [v for v in namespace.values() if getattr(v, "_cache", None) is not None and hasattr(v, "py_func")]


def flush_if_changed(namespace: dict) -> bool:
    """Empty the cache entries of every compiled function in ``namespace`` (a module's ``globals()``) when
    the values and source files they are built from differ from those recorded at the last flush, and
    record them; True if it flushed. Cheap when nothing changed (the stamp and those source files read,
    about 1 ms). A cache folder museum cannot write (numba then caches nothing there either) is left
    alone."""
    found = [d for d in dispatchers(namespace) if d._cache.cache_path]
    if not found:
        return False
    tag = f"py{sys.version_info[0]}{sys.version_info[1]}"
    stamp = Path(found[0]._cache.cache_path) / f"{namespace['__name__']}.values.{tag}.sha256"
    want = digest(namespace)
    try:
        if stamp.read_text() == want:
            return False
    except OSError:  # no stamp yet (a fresh cache), or unreadable: flush, as for a change
        pass
    from museum.files.atomic import write_atomic

    try:
        for d in found:
            d._cache.flush()
        write_atomic(stamp, want)
    except OSError:
        return False
    _say_compiling()
    return True


_said = False


def _say_compiling() -> None:
    """One line, once per process, before numba compiles what it has no cache for: a first run on a machine
    (or after an update) is otherwise a minute of silence."""
    global _said
    if not _said:
        _said = True
        print("museum: compiling the simulator for this machine, once (about a minute on 2 cores; later runs "
              "load it from numba's cache in about a second)", file=sys.stderr, flush=True)  # fmt: skip
