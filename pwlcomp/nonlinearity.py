"""Static actuator maps: pure math, numpy in, numpy out.

``PiecewiseLinear`` is the paper's actuator characteristic ``T = P(u)``
(Eq. 5) generalised to any number of segments. Its evaluation is the kernel
:func:`pwl_map`, shared by the block-diagram and the fused backends.

::

          T
          |        / slope m_K
          |      /
          |    / m_1           P is continuous, P(0) = 0, and linear
     -----+--/--------- u      between consecutive breakpoints
         /|
   m_0 /  |
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _validate as _v
from ._jit import jitable

__all__ = ["Nonlinearity", "PiecewiseLinear", "pwl_map"]


class Nonlinearity:
    """Base class of every actuator model usable as ``PaperConfig.actuator``.

    A static model maps ``u`` to ``T`` through :func:`pwl_map` with the arrays
    of :meth:`kernel_arrays`; ``nstates == 0``. Dynamic models (with memory)
    set ``nstates > 0`` and are handled by :func:`pwlcomp.blocks.actuator`.
    """

    nstates = 0


@jitable
def pwl_map(u, knots, values, slopes):
    """Evaluate a continuous piecewise-linear map.

    ``knots`` (K, increasing) are the breakpoints, ``values`` (K) the map at
    the knots and ``slopes`` (K + 1) the slope of each segment, leftmost
    first. Beyond the outer knots the end segments extend linearly. With
    ``K = 0`` the map is ``slopes[0] * u``. Works on a float or an array (the
    fused backend compiles the scalar form).
    """
    if knots.shape[0] == 0:
        return slopes[0] * u
    j = np.searchsorted(knots, u, side="right")
    a = np.maximum(j - 1, 0)
    return values[a] + slopes[j] * (u - knots[a])


def _integral_from_zero(x: float, breakpoints, slopes) -> float:
    """``int_0^x slope(s) ds`` for a piecewise-constant slope function."""
    edges = (-math.inf, *breakpoints, math.inf)
    lo, hi = min(0.0, x), max(0.0, x)
    total = 0.0
    for j, m in enumerate(slopes):
        a, b = max(lo, edges[j]), min(hi, edges[j + 1])
        if b > a:
            total += m * (b - a)
    return total if x >= 0 else -total


@dataclass(frozen=True)
class PiecewiseLinear(Nonlinearity):
    """Continuous, strictly increasing multi-segment piecewise-linear map.

    ``P(0) = 0``; between ``breakpoints[i-1]`` and ``breakpoints[i]`` the
    slope is ``slopes[i]`` (``slopes[0]`` left of the first breakpoint,
    ``slopes[-1]`` right of the last).

    Parameters
    ----------
    breakpoints : sequence of float
        K strictly increasing, finite breakpoints (K >= 0).
    slopes : sequence of float
        K + 1 finite slopes, all > 0.

    Raises
    ------
    TypeError
        If either argument is not a sequence of real numbers.
    ValueError
        If a value is non-finite, a slope is not positive, the breakpoints do
        not increase strictly, or the lengths do not match.

    Examples
    --------
    >>> p = PiecewiseLinear.from_paper(1.0, 2.0, 0.7, 0.5, 0.7, -0.6)
    >>> float(p(1.0)), float(p(-1.0))
    (1.3, -0.62)
    >>> float(p.inverse(1.3))
    1.0
    """

    breakpoints: tuple[float, ...]
    slopes: tuple[float, ...]
    _values: np.ndarray = field(init=False, repr=False, compare=False)

    #: slopes may be zero for subclasses that allow flat segments
    _allow_zero_slope = False

    def __post_init__(self):
        b = _v.real_sequence("breakpoints", self.breakpoints)
        s = _v.real_sequence("slopes", self.slopes, min_length=1)
        for i, m in enumerate(s):
            if self._allow_zero_slope:
                if m < 0:
                    raise ValueError(f"slopes[{i}] must be >= 0, got {m!r}")
            elif not m > 0:
                raise ValueError(f"slopes[{i}] must be > 0, got {m!r}")
        if len(s) != len(b) + 1:
            raise ValueError(
                f"slopes must have len(breakpoints) + 1 = {len(b) + 1} "
                f"element(s), got {len(s)}"
            )
        for i in range(1, len(b)):
            if not b[i] > b[i - 1]:
                raise ValueError(
                    f"breakpoints must be strictly increasing, got "
                    f"breakpoints[{i - 1}] = {b[i - 1]!r} >= "
                    f"breakpoints[{i}] = {b[i]!r}"
                )
        object.__setattr__(self, "breakpoints", b)
        object.__setattr__(self, "slopes", s)
        values = np.array([_integral_from_zero(x, b, s) for x in b], dtype=float)
        object.__setattr__(self, "_values", values)

    # -- construction -----------------------------------------------------
    @classmethod
    def from_paper(
        cls,
        mr1: float = 1.0,
        mr2: float = 2.0,
        ml1: float = 0.7,
        ml2: float = 0.5,
        ur: float = 0.7,
        ul: float = -0.6,
    ) -> "PiecewiseLinear":
        """The four-segment map of the paper's Eq. (5).

        Slopes ``ml2, ml1`` left of zero (breakpoint ``ul < 0``) and
        ``mr1, mr2`` right of zero (breakpoint ``ur > 0``); zero is a
        breakpoint too because ``ml1`` and ``mr1`` differ in general. The
        defaults are the values of the paper's Section 5.
        """
        ur = _v.real("ur", ur)
        ul = _v.real("ul", ul)
        if not ur > 0:
            raise ValueError(f"ur must be > 0, got {ur!r}")
        if not ul < 0:
            raise ValueError(f"ul must be < 0, got {ul!r}")
        return cls((ul, 0.0, ur), (ml2, ml1, mr1, mr2))

    # -- kernel data (shared with the fused backend) ----------------------
    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(knots, values, slopes)`` as float arrays, for :func:`pwl_map`."""
        return (
            np.array(self.breakpoints, dtype=float),
            self._values.copy(),
            np.array(self.slopes, dtype=float),
        )

    def inverse_kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same for the inverse map (knots and values swap, slopes invert)."""
        knots, values, slopes = self.kernel_arrays()
        if np.any(slopes == 0):
            raise ValueError(f"{type(self).__name__} has a flat segment: no inverse")
        return values, knots, 1.0 / slopes

    # -- evaluation --------------------------------------------------------
    def __call__(self, u):
        """``T = P(u)``: a float for a scalar, an array for an array."""
        return _evaluate(u, *self.kernel_arrays())

    def inverse(self, T):
        """The exact inverse ``u = P^{-1}(T)``."""
        return _evaluate(T, *self.inverse_kernel_arrays())

    def slope(self, u):
        """``dP/du``; at a breakpoint the slope of the segment to its right."""
        u_arr = np.asarray(u, dtype=float)
        j = np.searchsorted(np.array(self.breakpoints, dtype=float), u_arr, side="right")
        out = np.array(self.slopes, dtype=float)[j]
        return float(out) if out.ndim == 0 else out

    @property
    def segments(self) -> list[tuple[float, float, float]]:
        """``[(u_low, u_high, slope), ...]`` left to right (outer ends infinite)."""
        edges = (-math.inf, *self.breakpoints, math.inf)
        return [(edges[j], edges[j + 1], m) for j, m in enumerate(self.slopes)]

    def to_dict(self) -> dict:
        """Plain-data form (for JSON reports and TOML round trips)."""
        return {
            "kind": type(self).__name__,
            "breakpoints": list(self.breakpoints),
            "slopes": list(self.slopes),
        }


def _evaluate(x, knots, values, slopes):
    arr = np.asarray(x, dtype=float)
    out = pwl_map(arr, knots, values, slopes)
    return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)
