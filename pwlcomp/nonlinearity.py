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
from dataclasses import dataclass, fields

import numpy as np

from . import _validate as _v
from ._jit import jitable

__all__ = [
    "Nonlinearity",
    "PiecewiseLinear",
    "DeadZone",
    "Saturation",
    "Backlash",
    "pwl_map",
    "inverse_map",
    "backlash_output",
    "backlash_rate",
    "backlash_inverse",
]


class Nonlinearity:
    """Base class of every actuator model usable as ``PaperConfig.actuator``.

    A static model maps ``u`` to ``T`` through :func:`pwl_map` with the arrays
    of :meth:`kernel_arrays`; ``nstates == 0``. Dynamic models (with memory)
    set ``nstates > 0`` and are handled by :func:`pwlcomp.blocks.actuator`.
    """

    nstates = 0
    #: the outputs the actuator can deliver (``Saturation`` is bounded)
    output_range = (-math.inf, math.inf)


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


@jitable
def inverse_map(T, knots, values, slopes, gap_lo, gap_hi):
    """A (right-)inverse: ``pwl_map`` plus a jump ``gap_lo``/``gap_hi`` across 0.

    ``gap_lo = gap_hi = 0`` for a continuous inverse; a dead-zone's right
    inverse jumps from ``left`` to ``right`` as ``T`` crosses zero.
    """
    return pwl_map(T, knots, values, slopes) + gap_hi * (T > 0) + gap_lo * (T < 0)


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


class _PiecewiseMap(Nonlinearity):
    """Shared machinery of the static piecewise-linear actuator models.

    Subclasses call :meth:`_build` from ``__post_init__`` with their
    breakpoints and slopes; evaluation, inverse and slope live here once.
    """

    def _build(self, breakpoints, slopes, *, allow_zero_slope=False, prefix=""):
        b = _v.real_sequence(f"{prefix}breakpoints", breakpoints)
        s = _v.real_sequence(f"{prefix}slopes", slopes, min_length=1)
        for i, m in enumerate(s):
            if allow_zero_slope:
                if m < 0:
                    raise ValueError(f"{prefix}slopes[{i}] must be >= 0, got {m!r}")
            elif not m > 0:
                raise ValueError(f"{prefix}slopes[{i}] must be > 0, got {m!r}")
        if len(s) != len(b) + 1:
            raise ValueError(
                f"{prefix}slopes must have len(breakpoints) + 1 = {len(b) + 1} "
                f"element(s), got {len(s)}"
            )
        for i in range(1, len(b)):
            if not b[i] > b[i - 1]:
                raise ValueError(
                    f"{prefix}breakpoints must be strictly increasing, got "
                    f"breakpoints[{i - 1}] = {b[i - 1]!r} >= "
                    f"breakpoints[{i}] = {b[i]!r}"
                )
        values = np.array([_integral_from_zero(x, b, s) for x in b], dtype=float)
        if not np.all(np.isfinite(values)):
            raise ValueError(
                f"{prefix}breakpoints and slopes give a map value that overflows "
                f"(P at the breakpoints: {values.tolist()!r})"
            )
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_s", s)
        object.__setattr__(self, "_values", values)

    # -- kernel data (shared with the fused backend) ----------------------
    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(knots, values, slopes)`` as float arrays, for :func:`pwl_map`."""
        return (
            np.array(self._b, dtype=float),
            self._values.copy(),
            np.array(self._s, dtype=float),
        )

    def inverse_kernel(self):
        """``(knots, values, slopes, gap_lo, gap_hi)`` for :func:`inverse_map`."""
        knots, values, slopes = self.kernel_arrays()
        return values, knots, 1.0 / slopes, 0.0, 0.0

    # -- evaluation --------------------------------------------------------
    def __call__(self, u):
        """``T = P(u)``: a float for a scalar, an array for an array."""
        return _evaluate(u, *self.kernel_arrays())

    def inverse(self, T):
        """The exact inverse ``u = P^{-1}(T)`` (a right-inverse for subclasses)."""
        arr = np.asarray(T, dtype=float)
        out = inverse_map(arr, *self.inverse_kernel())
        return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)

    def slope(self, u):
        """``dP/du``; at a breakpoint the slope of the segment to its right."""
        u_arr = np.asarray(u, dtype=float)
        j = np.searchsorted(np.array(self._b, dtype=float), u_arr, side="right")
        out = np.array(self._s, dtype=float)[j]
        return float(out) if out.ndim == 0 else out

    @property
    def segments(self) -> list[tuple[float, float, float]]:
        """``[(u_low, u_high, slope), ...]`` left to right (outer ends infinite)."""
        edges = (-math.inf, *self._b, math.inf)
        return [(edges[j], edges[j + 1], m) for j, m in enumerate(self._s)]

    def to_dict(self) -> dict:
        """Plain-data form (for JSON reports and TOML round trips)."""
        out = {"kind": type(self).__name__}
        out.update({f.name: getattr(self, f.name) for f in fields(self)})
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


@dataclass(frozen=True)
class PiecewiseLinear(_PiecewiseMap):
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

    def __post_init__(self):
        self._build(self.breakpoints, self.slopes)
        object.__setattr__(self, "breakpoints", self._b)
        object.__setattr__(self, "slopes", self._s)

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


def _around_zero(cls: str, lo_name: str, lo, hi_name: str, hi) -> tuple[float, float]:
    """Check ``lo < 0 < hi`` (both finite reals) for the edges of a zone around zero."""
    lo_v = _v.real(f"{cls}.{lo_name}", lo)
    hi_v = _v.real(f"{cls}.{hi_name}", hi)
    if not lo_v < 0:
        raise ValueError(f"{cls}.{lo_name} must be < 0, got {lo!r}")
    if not hi_v > 0:
        raise ValueError(f"{cls}.{hi_name} must be > 0, got {hi!r}")
    return lo_v, hi_v


@dataclass(frozen=True)
class DeadZone(_PiecewiseMap):
    """Dead-zone: ``T = 0`` for ``left <= u <= right``, linear outside.

    The piecewise-linear map with slopes ``(slope_left, 0, slope_right)``.
    Its inverse is the standard right-inverse ``u = right + T/slope_right``
    for ``T > 0``, ``left + T/slope_left`` for ``T < 0`` and 0 at ``T = 0``.

    Examples
    --------
    >>> dz = DeadZone(-0.15, 0.2)
    >>> float(dz(0.1)), float(dz(0.5)), float(dz(-0.25))
    (0.0, 0.3, -0.1)
    """

    left: float
    right: float
    slope_left: float = 1.0
    slope_right: float = 1.0

    def __post_init__(self):
        left, right = _around_zero("DeadZone", "left", self.left, "right", self.right)
        sl = _v.real("DeadZone.slope_left", self.slope_left, positive=True)
        sr = _v.real("DeadZone.slope_right", self.slope_right, positive=True)
        for name, v in (("left", left), ("right", right), ("slope_left", sl),
                        ("slope_right", sr)):
            object.__setattr__(self, name, v)
        self._build((left, right), (sl, 0.0, sr), allow_zero_slope=True,
                    prefix="DeadZone.")

    def inverse_kernel(self):
        zero = np.zeros(1)
        return zero, zero, np.array([1.0 / self.slope_left, 1.0 / self.slope_right]), \
            self.left, self.right


@dataclass(frozen=True)
class Saturation(_PiecewiseMap):
    """Saturation: ``T = clip(u, lower, upper)``.

    It has no inverse beyond its limits: :meth:`inverse` (and mode
    ``"inverse"``) clips the demand to ``[lower, upper]`` and passes it on,
    which is the identity inside the limits.

    Examples
    --------
    >>> float(Saturation(-0.5, 0.5)(2.0))
    0.5
    """

    lower: float
    upper: float

    @property
    def output_range(self):
        return (self.lower, self.upper)

    def __post_init__(self):
        lo, hi = _around_zero("Saturation", "lower", self.lower, "upper", self.upper)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        self._build((lo, hi), (0.0, 1.0, 0.0), allow_zero_slope=True,
                    prefix="Saturation.")

    def inverse_kernel(self):
        return self.kernel_arrays() + (0.0, 0.0)


@jitable
def backlash_output(m, u, half_width, slope):
    """Backlash (play) output: the memory ``m`` clamped into the contact band.

    The band is ``[slope (u - half_width), slope (u + half_width)]``: inside
    it the gears are out of contact and ``T`` holds; at its edges ``T``
    follows ``u`` with ``slope``.
    """
    lo = slope * (u - half_width)
    hi = slope * (u + half_width)
    return min(max(m, lo), hi)


@jitable
def backlash_rate(m, u, half_width, slope, tau):
    """``dm/dt``: the memory relaxes onto the output with time constant ``tau``."""
    return (backlash_output(m, u, half_width, slope) - m) / tau


@jitable
def backlash_inverse(T_des, rate, half_width, slope, delta):
    """Right-inverse of backlash: ``u = T_des/slope + half_width sgn(dT_des/dt)``.

    The sign of the demand's rate says which side of the play must be in
    contact; ``tanh(rate / delta)`` smooths it (``delta`` in units of the
    rate; 0 is the exact sign).
    """
    if delta > 0.0:
        s = np.tanh(rate / delta)
    else:
        s = np.sign(rate)
    return T_des / slope + half_width * s


@dataclass(frozen=True)
class Backlash(Nonlinearity):
    """Backlash of total ``width`` (in ``u``) and ``slope``, memory as an ODE state.

    The output is ``T = clamp(m, slope (u - width/2), slope (u + width/2))``
    and the memory ``m`` (the block's state) obeys
    ``dm/dt = (T - m) / time_constant``. The output is exact whenever
    ``m`` is inside the band; when ``u`` drives the band past ``m``, ``m``
    follows within ``time_constant``, so a reversal is seen at most
    ``time_constant`` late. No Python-side memory: trial steps of the solver
    cannot corrupt it.

    Examples
    --------
    >>> bl = Backlash(0.1)
    >>> bl.output(0.0, 0.5), bl.output(0.45, 0.4)   # pushing up, then inside the play
    (0.45, 0.45)
    """

    width: float
    slope: float = 1.0
    initial_output: float = 0.0
    time_constant: float = 1e-3

    nstates = 1

    def __post_init__(self):
        w = _v.real("Backlash.width", self.width, positive=True)
        m = _v.real("Backlash.slope", self.slope, positive=True)
        y0 = _v.real("Backlash.initial_output", self.initial_output)
        tau = _v.real("Backlash.time_constant", self.time_constant, positive=True)
        if abs(y0) > m * w / 2:
            raise ValueError(
                f"Backlash.initial_output must lie in the play at u = 0, "
                f"|initial_output| <= slope*width/2 = {m * w / 2!r}, got {self.initial_output!r}"
            )
        for name, v in (("width", w), ("slope", m), ("initial_output", y0),
                        ("time_constant", tau)):
            object.__setattr__(self, name, v)

    def output(self, memory, u):
        """``T`` for memory ``m`` and input ``u``."""
        return float(backlash_output(float(memory), float(u), self.width / 2, self.slope))

    def rate(self, memory, u):
        """``dm/dt``."""
        return float(backlash_rate(float(memory), float(u), self.width / 2, self.slope,
                                   self.time_constant))

    def kernel_params(self) -> tuple[float, float, float]:
        """``(half_width, slope, time_constant)``."""
        return self.width / 2, self.slope, self.time_constant

    def __call__(self, u):
        """The static part: ``slope * u`` at the centre of the play (no memory)."""
        raise TypeError("Backlash has memory: use output(memory, u) or a simulation")

    def inverse(self, T, rate=0.0, delta=0.0):
        """Right-inverse ``T/slope + (width/2) sgn(rate)`` (needs the direction)."""
        return float(backlash_inverse(float(T), float(rate), self.width / 2, self.slope,
                                      float(delta)))

    def to_dict(self) -> dict:
        out = {"kind": "Backlash"}
        out.update({f.name: getattr(self, f.name) for f in fields(self)})
        return out


def _evaluate(x, knots, values, slopes):
    arr = np.asarray(x, dtype=float)
    out = pwl_map(arr, knots, values, slopes)
    return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)
