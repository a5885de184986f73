"""One source, two executions.

The math kernels of pwlcomp (actuator maps, plant, PI law, filter,
compensator) are written once, in plain numpy that numba understands.
``jitable`` marks them: called from Python they run as ordinary Python (the
``"blocks"`` backend); called from a numba-compiled function they are compiled
into it (the ``"fused"`` backend). There is therefore no second copy of any
equation to drift out of step.
"""

from __future__ import annotations

try:  # numba is a runtime dependency, but the math must not hinge on it
    from numba.extending import register_jitable as jitable

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def jitable(func):  # type: ignore[no-redef]
        return func


__all__ = ["jitable", "HAVE_NUMBA"]
