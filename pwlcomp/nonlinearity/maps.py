"""The static piecewise-linear actuators: :class:`PiecewiseLinear`, :class:`DeadZone`,
:class:`Saturation` (one shared machinery, :class:`_PiecewiseMap`).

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

from dataclasses import dataclass, replace

import numpy as np

from .. import _validate as _v
from .base import Nonlinearity, _real_array, relative_factors
from .kernels import STATIC_MAP, ActuatorKernel, InverseKernel, inverse_map
from .kernels import as_arrays as _arrays

__all__ = ["PiecewiseLinear", "DeadZone", "Saturation", "IDEAL"]


def _values_at_breakpoints(breakpoints, slopes) -> np.ndarray:
    """``P(b_i) = ∫₀^{b_i} slope`` for every breakpoint, in O(K).

    Accumulated outward from 0, segment by segment (a quadratic loop took 2.5 s
    for 3 000 breakpoints).
    """
    b = list(breakpoints)
    values = [0.0] * len(b)
    k = next((i for i, x in enumerate(b) if x >= 0), len(b))  # first breakpoint >= 0
    total, prev = 0.0, 0.0
    for i in range(k, len(b)):  # slope of (b[i-1], b[i]) is slopes[i]
        total += slopes[i] * (b[i] - prev)
        values[i], prev = total, b[i]
    total, prev = 0.0, 0.0
    for i in range(k - 1, -1, -1):  # slope of (b[i], b[i+1]) is slopes[i+1]
        total += slopes[i + 1] * (prev - b[i])
        values[i], prev = -total, b[i]
    return np.array(values, dtype=float)


class _PiecewiseMap(Nonlinearity):
    """Shared machinery of the static piecewise-linear actuator models.

    Subclasses call :meth:`_build` from ``__post_init__`` with their
    breakpoints and slopes; evaluation, inverse and slope live here once.
    """

    _b: tuple[float, ...]
    _s: tuple[float, ...]
    _values: np.ndarray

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
        values = _values_at_breakpoints(b, s)
        if not np.all(np.isfinite(values)):
            raise ValueError(
                f"{prefix}breakpoints and slopes give a map value that overflows "
                f"(P at the breakpoints: {values.tolist()!r})"
            )
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_s", s)
        object.__setattr__(self, "_values", values)

    # -- the interface ---------------------------------------------------
    def kernel(self) -> ActuatorKernel:
        """The static map: knots at the breakpoints, ``P`` there, the slopes.

        Returns
        -------
        ActuatorKernel
            Of kind :data:`~pwlcomp.nonlinearity.kernels.STATIC_MAP`.
        """
        return ActuatorKernel(STATIC_MAP, *_arrays(self._b, self._values, self._s, ()))

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(knots, values, slopes)`` as float arrays (for ``actuator_kernels.pwl_map``).

        Returns
        -------
        tuple of numpy.ndarray
            The breakpoints, ``P`` at the breakpoints, and the slopes.
        """
        k = self.kernel()
        return k.knots, k.values, k.slopes

    # -- evaluation --------------------------------------------------------
    def inverse(self, T):
        """The exact inverse ``u = P^{-1}(T)`` (a right-inverse for subclasses).

        Parameters
        ----------
        T : float or array_like
            Output(s) to invert.

        Returns
        -------
        float or numpy.ndarray
            ``u``, a float for a scalar ``T``.

        Raises
        ------
        TypeError
            If ``T`` is not real.
        """
        arr = _real_array("T", T)
        k = self.inverse_kernel()
        out = inverse_map(arr, k.knots, k.values, k.slopes, k.params[0], k.params[1])
        return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)

    def slope(self, u):
        """``dP/du``; at a breakpoint the slope of the segment to its right.

        Parameters
        ----------
        u : float or array_like
            Input(s).

        Returns
        -------
        float or numpy.ndarray
            The slope(s), a float for a scalar ``u``.

        Raises
        ------
        TypeError
            If ``u`` is not real.

        Examples
        --------
        >>> p = PiecewiseLinear.from_paper()
        >>> p.slope(0.0), p.slope(-0.1), p.slope([0.7, 1.0]).tolist()
        (1.0, 0.7, [2.0, 2.0])
        """
        u_arr = _real_array("u", u)
        j = np.searchsorted(np.array(self._b, dtype=float), u_arr, side="right")
        out = np.array(self._s, dtype=float)[j]
        return float(out) if out.ndim == 0 else out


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
    ) -> PiecewiseLinear:
        """The four-segment map of the paper's Eq. (5).

        Slopes ``ml2, ml1`` left of zero (breakpoint ``ul < 0``) and
        ``mr1, mr2`` right of zero (breakpoint ``ur > 0``); zero is a
        breakpoint too because ``ml1`` and ``mr1`` differ in general. The
        defaults are the values of the paper's Section 5.

        Parameters
        ----------
        mr1, mr2 : float
            Slopes right of zero: on ``(0, ur]`` and beyond ``ur``.
        ml1, ml2 : float
            Slopes left of zero: on ``[ul, 0)`` and below ``ul``.
        ur, ul : float
            The outer breakpoints, ``ur > 0 > ul``.

        Returns
        -------
        PiecewiseLinear
            Breakpoints ``(ul, 0, ur)``, slopes ``(ml2, ml1, mr1, mr2)``.

        Raises
        ------
        TypeError
            If a value is not a real number.
        ValueError
            If ``ur <= 0``, ``ul >= 0``, or a slope is not positive.
        """
        ur = _v.real("ur", ur)
        ul = _v.real("ul", ul)
        if not ur > 0:
            raise ValueError(f"ur must be > 0, got {ur!r}")
        if not ul < 0:
            raise ValueError(f"ul must be < 0, got {ul!r}")
        return cls((ul, 0.0, ur), (ml2, ml1, mr1, mr2))

    def describe(self) -> str:
        """A short text for reports: ``breakpoints [...], slopes [...]``.

        Returns
        -------
        str
        """
        return f"breakpoints {list(self.breakpoints)}, slopes {list(self.slopes)}"

    def scaled(self, scale: float) -> PiecewiseLinear:
        """A copy with every slope multiplied by ``scale`` (worn gearing).

        Parameters
        ----------
        scale : float
            The factor on every slope, ``> 0``.

        Returns
        -------
        PiecewiseLinear
            Same breakpoints, scaled slopes.

        Raises
        ------
        TypeError, ValueError
            If ``scale`` is not a positive real number.
        """
        scale = _v.real("scale", scale, positive=True)
        return PiecewiseLinear(self.breakpoints, tuple(m * scale for m in self.slopes))

    def perturbed(self, rng, spread_slopes, spread_breakpoints, max_tries=1000):
        """Each slope and breakpoint scaled by its own factor in ``1 ± spread``.

        Signs are kept (a breakpoint at 0 stays at 0); a draw whose breakpoints
        would change order is drawn again.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes, spread_breakpoints : float
            Relative half-widths of the factors, in ``[0, 1)``.
        max_tries : int
            How many draws to try before giving up.

        Returns
        -------
        PiecewiseLinear

        Raises
        ------
        ValueError
            If no draw out of ``max_tries`` keeps the breakpoints in order.
        """
        for _ in range(max_tries):
            b = tuple(np.asarray(self.breakpoints)
                      * relative_factors(rng, spread_breakpoints, len(self.breakpoints)))
            s = tuple(np.asarray(self.slopes)
                      * relative_factors(rng, spread_slopes, len(self.slopes)))
            if all(b[i] > b[i - 1] for i in range(1, len(b))):
                return PiecewiseLinear(tuple(map(float, b)), tuple(map(float, s)))
        raise ValueError(
            f"spread_breakpoints = {spread_breakpoints!r} is too wide to keep the breakpoints "
            f"{self.breakpoints!r} in order; use a smaller spread"
        )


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

    Parameters
    ----------
    left, right : float
        The zone's edges, ``left < 0 < right``.
    slope_left, slope_right : float
        Slopes outside the zone, ``> 0``.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real, or out of range (the message
        names the field).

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

    def inverse_kernel(self) -> InverseKernel:
        """The right-inverse: a jump from ``left`` to ``right`` as ``T`` crosses 0.

        Returns
        -------
        InverseKernel
            ``u = right + T/slope_right`` for ``T > 0``, ``left +
            T/slope_left`` for ``T < 0``, 0 at ``T = 0``.
        """
        return InverseKernel(STATIC_MAP, *_arrays(
            (0.0,), (0.0,), (1.0 / self.slope_left, 1.0 / self.slope_right),
            (self.left, self.right)))

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """The edges and the two slopes, each scaled by its own factor in ``1 ± spread``.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes, spread_breakpoints : float
            Relative half-widths of the factors on the slopes and on the edges,
            in ``[0, 1)``.

        Returns
        -------
        DeadZone
        """
        fb = relative_factors(rng, spread_breakpoints, 2)
        fs = relative_factors(rng, spread_slopes, 2)
        return replace(self, left=float(self.left * fb[0]), right=float(self.right * fb[1]),
                       slope_left=float(self.slope_left * fs[0]),
                       slope_right=float(self.slope_right * fs[1]))


@dataclass(frozen=True)
class Saturation(_PiecewiseMap):
    """Saturation: ``T = clip(u, lower, upper)``.

    It has no inverse beyond its limits: :meth:`inverse` (and mode
    ``"inverse"``) clips the demand to ``[lower, upper]`` and passes it on,
    which is the identity inside the limits.

    Parameters
    ----------
    lower, upper : float
        The limits, ``lower < 0 < upper``.

    Raises
    ------
    TypeError, ValueError
        For a limit that is not a finite real, or on the wrong side of zero.

    Examples
    --------
    >>> float(Saturation(-0.5, 0.5)(2.0))
    0.5
    """

    lower: float
    upper: float

    def __post_init__(self):
        lo, hi = _around_zero("Saturation", "lower", self.lower, "upper", self.upper)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        self._build((lo, hi), (0.0, 1.0, 0.0), allow_zero_slope=True,
                    prefix="Saturation.")

    def inverse_kernel(self) -> InverseKernel:
        """The map itself: the identity inside the limits, the demand clipped outside.

        Returns
        -------
        InverseKernel
        """
        knots, values, slopes = self.kernel_arrays()
        return InverseKernel(STATIC_MAP, *_arrays(knots, values, slopes, (0.0, 0.0)))

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """The limits drawn (no slope to draw: unit slope between them).

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes : float
            Unused: a saturation's slope is 1.
        spread_breakpoints : float
            Relative half-width of the factor on each limit, in ``[0, 1)``.

        Returns
        -------
        Saturation
        """
        fb = relative_factors(rng, spread_breakpoints, 2)
        return replace(self, lower=float(self.lower * fb[0]), upper=float(self.upper * fb[1]))


#: the ideal actuator ``T = u`` (mode ``"linear"``)
IDEAL = PiecewiseLinear((), (1.0,))
