"""One source, two executions.

The math kernels of pwlcomp (actuator maps, plant, PI law, filter,
compensator) are written once, in plain numpy that numba understands.
``jitable`` marks them: called from Python they run as ordinary Python (the
``"blocks"`` backend); called from a numba-compiled function they are compiled
into it (the ``"fused"`` backend). There is therefore no second copy of any
equation to drift out of step.

numba keys its on-disk cache of a compiled function on that function's own
source file only, while the compiled code holds every kernel and every
module-level constant it reads from other modules. :func:`check_cache` keeps
such a cache honest: it ties it to every module the compiled one imports
from (transitively, within pwlcomp), so an entry compiled from other sources
is never loaded.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from pathlib import Path

try:  # numba is a runtime dependency, but the math must not hinge on it
    from numba.extending import register_jitable as _register_jitable

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False
    _register_jitable = None  # type: ignore[assignment]

#: the kernels compiled without reference counting (``jitable(nrt=False)``), by name
NRT_FREE: dict[str, object] = {}


def jitable(func=None, *, nrt: bool = False):
    """Mark ``func`` as a kernel: plain Python from Python, compiled into a numba caller.

    ``@jitable`` (``nrt=False``, the default) is for a kernel that allocates
    no array and returns none: it is compiled without numba's reference
    counting, which otherwise costs two atomic operations per array argument
    per call (about 50 ns for an actuator with four arrays, per sample of the
    sampled loop). numba refuses to compile such a kernel if it allocates;
    that it returns no array (a caller that counts references would release
    it once too often) is checked by ``tests/test_kernels.py`` against the
    kernel's docstring. ``@jitable(nrt=True)`` is for the kernels that
    allocate (the convenience forms returning a new array).

    Parameters
    ----------
    func : callable, optional
        The kernel (with ``nrt`` given, ``jitable`` returns the decorator).
    nrt : bool, default False
        Compile with numba's runtime (allocation, reference counting).

    Returns
    -------
    callable
        ``func`` itself, registered with numba.
    """
    def mark(f):
        if _register_jitable is None:  # pragma: no cover
            return f
        if not nrt:
            NRT_FREE[f"{f.__module__}.{f.__qualname__}"] = f
        return _register_jitable(_nrt=nrt)(f)

    return mark if func is None else mark(func)


def njit_free(**options):
    """``numba.njit(**options)`` without numba's reference counting (``_nrt=False``).

    For the compiled loops' per-step functions: each view they make of an array would
    otherwise cost two atomic operations (70 % of the sampled linear loop's time, 21 % of
    a continuous nn run's). Such a function must make no array and return none (an
    array returned to a caller that counts references is released once too often):
    numba refuses the first, ``tests/simulation/test_fused.py`` checks the second.

    Parameters
    ----------
    **options
        numba.njit's (``cache``, ``error_model``, ...).

    Returns
    -------
    callable
        The decorator (the identity without numba).
    """
    if not HAVE_NUMBA:  # pragma: no cover
        return lambda func: func
    from numba import njit  # noqa: PLC0415

    return njit(_nrt=False, **options)  # type: ignore[call-overload]  # (stubs lack _nrt)


__all__ = ["jitable", "NRT_FREE", "HAVE_NUMBA", "check_cache", "source_closure", "compiled",
           "known_size", "size_type", "njit_free"]


def known_size(n):
    """A size given as an int, or as a tuple of that length: the int.

    A kernel that reads a size through this can be handed it either way. As a
    tuple (:func:`size_type`), numba compiles a version of the caller for that
    length, with the size a constant: its loops are unrolled, as C's are over a
    ``#define``. The operations, and so the numbers, are the same either way.

    Parameters
    ----------
    n : int or tuple
        The size, or a tuple of that many items.

    Returns
    -------
    int

    Examples
    --------
    >>> known_size(8), known_size(size_type(8))
    (8, 8)
    """
    return len(n) if isinstance(n, tuple) else int(n)


def size_type(n: int) -> tuple:
    """``n`` as a tuple of ``n`` zeros: a size that numba compiles in (:func:`known_size`).

    Parameters
    ----------
    n : int
        The size (at least 0).

    Returns
    -------
    tuple
    """
    return (0,) * int(n)


if HAVE_NUMBA:
    from numba import types as _types
    from numba.extending import overload as _overload

    @_overload(known_size, jit_options={"nogil": True})
    def _known_size(n):
        """numba's :func:`known_size`: a tuple's length is a constant of its type."""
        if isinstance(n, _types.BaseTuple):
            size = len(n)
            return lambda n: size
        if isinstance(n, _types.Integer):
            return lambda n: n
        return None

_PACKAGE = Path(__file__).resolve().parent


def _module_file(dotted: str) -> Path | None:
    """The source file of ``pwlcomp.<dotted>`` (a module or a package), if it exists."""
    base = _PACKAGE.joinpath(*dotted.split(".")) if dotted else _PACKAGE
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _dotted(path: Path) -> str:
    rel = path.relative_to(_PACKAGE).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


@functools.lru_cache(maxsize=None)
def _imports_of(f: Path) -> tuple[Path, ...]:
    """The pwlcomp modules ``f`` imports (relative imports, deferred ones too)."""
    dotted = _dotted(f)
    here = dotted.split(".") if dotted else []
    package = here if f.name == "__init__.py" else here[:-1]
    found = []
    stack: list = list(ast.parse(f.read_bytes()).body)
    while stack:  # statements only (an import is one), nested ones too: not every node
        node = stack.pop()
        for field in ("body", "orelse", "finalbody", "handlers", "cases"):
            stack.extend(getattr(node, field, None) or ())
        if not (isinstance(node, ast.ImportFrom) and node.level):
            continue
        base = package[: len(package) - node.level + 1]
        stem = ".".join(base + ([node.module] if node.module else []))
        targets = [stem] if node.module else []
        targets += [f"{stem}.{a.name}" if stem else a.name for a in node.names]
        found += [m for m in map(_module_file, targets) if m is not None]
    return tuple(found)


def source_closure(path) -> list[Path]:
    """The source files of ``path`` and of every pwlcomp module it imports, transitively.

    Parameters
    ----------
    path : str or pathlib.Path
        A module of the package.

    Returns
    -------
    list of pathlib.Path
        Sorted, ``path`` included. Read from the import statements (relative
        imports, deferred ones too), so a constant imported by name counts.
    """
    seen: set[Path] = set()
    todo = [Path(path).resolve()]
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.add(f)
            todo.extend(_imports_of(f))
    return sorted(seen)


def _digest(files) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(str(Path(f).relative_to(_PACKAGE)).encode())
        h.update(Path(f).read_bytes())
    if HAVE_NUMBA:
        import numba  # noqa: PLC0415

        h.update(numba.__version__.encode())
    return h.hexdigest()


def check_cache(dispatchers) -> str:
    """Tie numba's on-disk cache of ``dispatchers`` to every source they compile in.

    numba stamps each cached function with its own file's content hash and
    ignores an index whose stamp differs. This makes that stamp
    ``(numba's stamp, digest)``, the digest a hash of the :func:`source_closure`
    of the dispatchers' modules (and numba's version): an entry compiled from
    other kernels is never loaded, whichever process wrote it and when (a
    process that imported the old kernels and compiles after an edit writes
    under the old digest). Call it at import, before any of them compiles or
    loads.

    Parameters
    ----------
    dispatchers : iterable of numba dispatchers
        The compiled functions (``cache=True``).

    Returns
    -------
    str
        The digest ("" without numba or without a cache).
    """
    if not HAVE_NUMBA:  # pragma: no cover
        return ""
    dispatchers = list(dispatchers)
    caches = [c for c in (getattr(d, "_cache", None) for d in dispatchers)
              if c is not None and hasattr(c, "_cache_file")]
    if not caches:  # pragma: no cover - caching disabled
        return ""
    sources = {d.py_func.__code__.co_filename for d in dispatchers}
    digest = _digest(sorted({f for src in sources for f in source_closure(src)}))
    for cache in caches:
        index = cache._cache_file
        own = index._source_stamp
        if not (isinstance(own, tuple) and len(own) == 2 and own[1] == digest):
            index._source_stamp = (own, digest)
    return digest


@functools.lru_cache(maxsize=None)
def compiled(func):
    """A ``jitable`` kernel compiled on its own, for a caller in Python (numba's cache on disk).

    The block diagrams call the kernels from Python; the sampled ones call a
    compensator's step a dozen times per sample (python-control resolves the loop's
    signals by repeated evaluation), where the interpreted step costs far more than
    python-control itself. The compiled kernel is the same source, so it computes
    the same numbers as the interpreted one and as the fused loops (tested bit for
    bit); its cache is tied to its sources like theirs (:func:`check_cache`).

    Parameters
    ----------
    func : callable
        A ``jitable`` kernel.

    Returns
    -------
    callable
        Its numba dispatcher (``func`` itself without numba).
    """
    if not HAVE_NUMBA:  # pragma: no cover
        return func
    from numba import njit  # noqa: PLC0415

    dispatcher = njit(cache=True, error_model="numpy")(func)
    check_cache([dispatcher])
    return dispatcher

