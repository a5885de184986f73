"""Actuator models: the interface every actuator provides, and every kind of actuator.

:class:`Nonlinearity` spells out what the rest of pwlcomp asks an actuator
(python-control's ``DescribingFunctionNonlinearity`` is the model): the
compiled-kernel data (:meth:`~Nonlinearity.kernel`), its block's states, its
inverse model, its linear segments and slopes, a worn copy and a Monte Carlo
draw. Callers ask; they never test the type. A new actuator kind is one class
here (plus its tests) as long as its output is a piecewise-linear map or a
play (backlash); a genuinely new kind of kernel adds one branch to
:func:`~pwlcomp.actuator_kernels.actuator_output` /
:func:`~pwlcomp.actuator_kernels.actuator_rate`, which both backends call.

``PiecewiseLinear`` is the paper's actuator characteristic ``T = P(u)``
(Eq. 5) generalised to any number of segments. Its evaluation is the kernel
:func:`~pwlcomp.actuator_kernels.pwl_map`, shared by the block-diagram and the
fused backends (:mod:`pwlcomp.actuator_kernels` holds every actuator kernel).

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
import numbers
from dataclasses import dataclass, fields, replace

import numpy as np

from . import _validate as _v
from .actuator_kernels import (
    BACKLASH_INVERSE_DELTA,
    N_INVERSE_PARAMS,
    N_PARAMS,
    PLAY,
    STATIC_MAP,
    ActuatorKernel,
    InverseKernel,
    backlash_inverse,
    backlash_output,
    backlash_rate,
    inverse_map,
    pwl_map,
)
from .actuator_kernels import as_arrays as _arrays

__all__ = [
    "Nonlinearity",
    "PiecewiseLinear",
    "DeadZone",
    "Saturation",
    "Backlash",
    "IDEAL",
    "check_actuator",
    "check_inverse_kernel",
    "relative_factors",
]

# --------------------------------------------------------------------------
# the interface
# --------------------------------------------------------------------------
class Nonlinearity:
    """Base class of every actuator model usable as ``PaperConfig.actuator``.

    A subclass provides :meth:`kernel` (the data both backends compute from)
    and, where it makes sense, the other methods below; the defaults say
    plainly what is missing. Static models have ``nstates == 0``; a model with
    memory (backlash) has ``nstates > 0`` states, named by :attr:`state_names`,
    which are ODE states of its block (never Python attributes).
    """

    #: number of states of the actuator block (its memory)
    nstates = 0
    #: names of those states
    state_names: tuple[str, ...] = ()

    # -- what both backends need ----------------------------------------
    def kernel(self) -> ActuatorKernel:
        """The :class:`ActuatorKernel` that both backends evaluate."""
        raise NotImplementedError(
            f"{type(self).__name__} must provide kernel() -> pwlcomp.nonlinearity."
            "ActuatorKernel (a piecewise-linear map or a play) to be simulated")

    def inverse_kernel(self) -> InverseKernel:
        """The fixed inverse model of mode ``"inverse"`` (:class:`InverseKernel`).

        By default the exact inverse of a static map whose slopes are all
        positive: the map with knots and values swapped and slopes inverted.
        """
        k = self.kernel()
        if k.kind != STATIC_MAP or not np.all(k.slopes > 0):
            raise TypeError(f"{type(self).__name__} has no inverse model (mode 'inverse')")
        return InverseKernel(STATIC_MAP, *_arrays(k.values, k.knots, 1.0 / k.slopes,
                                                  (0.0, 0.0)))

    #: True if the inverse needs the rate of its demand (backlash: the direction)
    inverse_needs_rate = False

    def initial_state(self) -> np.ndarray:
        """The block's initial state (``nstates`` values)."""
        return np.zeros(self.nstates)

    @property
    def output_range(self) -> tuple[float, float]:
        """The outputs the actuator can deliver: bounded where an end segment is flat."""
        k = self.kernel()
        if k.kind != STATIC_MAP or k.knots.shape[0] == 0:
            return (-math.inf, math.inf)
        lo = -math.inf if k.slopes[0] > 0 else float(k.values[0])
        hi = math.inf if k.slopes[-1] > 0 else float(k.values[-1])
        return (lo, hi)

    # -- linear pieces (analysis, bounds) -----------------------------------
    @property
    def segments(self) -> list[tuple[float, float, float]]:
        """``[(u_low, u_high, slope), ...]`` left to right (outer ends infinite).

        A play in contact acts as its slope on the whole axis: one segment.
        """
        k = self.kernel()
        if k.kind == PLAY:
            return [(-math.inf, math.inf, float(k.params[1]))]
        edges = (-math.inf, *map(float, k.knots), math.inf)
        return [(edges[j], edges[j + 1], float(m)) for j, m in enumerate(k.slopes)]

    def segment_slopes(self) -> tuple[float, ...]:
        """The slope of every segment (the gains the linear loop can see)."""
        return tuple(float(m) for _, _, m in self.segments)

    def rest_output_bound(self) -> float:
        """Largest ``|T|`` the actuator can hold with ``u = 0`` (0 for a static map)."""
        return 0.0

    # -- copies ------------------------------------------------------------
    def scaled(self, scale: float) -> Nonlinearity:
        """A copy with every slope multiplied by ``scale`` (worn gearing)."""
        raise TypeError(f"{type(self).__name__} cannot be scaled (ActuatorChange.scaled); "
                        "give the changed actuator explicitly")

    def perturbed(self, rng, spread_slopes: float, spread_breakpoints: float) -> Nonlinearity:
        """A Monte Carlo draw around this actuator (see :func:`pwlcomp.draw_configs`)."""
        raise TypeError(f"cannot draw around an actuator of type {type(self).__name__}")

    def compatible_with(self, other: Nonlinearity) -> bool:
        """Whether ``other`` can replace this one mid-run (same kind of kernel and states)."""
        return (self.kernel().kind == other.kernel().kind
                and self.state_names == other.state_names)

    # -- evaluation -------------------------------------------------------
    def __call__(self, u):
        """``T = P(u)``: a float for a scalar, an array for an array (static models)."""
        if self.nstates:
            raise TypeError(f"{type(self).__name__} has memory: use a simulation "
                            "(its output depends on its state)")
        k = self.kernel()
        return _evaluate(u, k.knots, k.values, k.slopes)

    def _isstatic(self) -> bool:
        """python-control's test (``control.describing_function``): no memory."""
        return self.nstates == 0

    def describe(self) -> str:
        """A short text for reports: ``Kind(field = value, ...)``.

        Returns
        -------
        str
        """
        d = self.to_dict()
        kind = d.pop("kind")
        return f"{kind}(" + ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                                      for k, v in d.items()) + ")"

    def to_dict(self) -> dict:
        """Plain-data form (for JSON reports and TOML round trips)."""
        out = {"kind": type(self).__name__}
        out.update({f.name: getattr(self, f.name) for f in fields(self)})  # type: ignore[arg-type]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


def check_actuator(name: str, value) -> Nonlinearity:
    """Return ``value`` if it is an actuator both backends can simulate identically.

    It must be a :class:`Nonlinearity` whose :meth:`~Nonlinearity.kernel` gives
    well-formed data (a known kind, array lengths that match, the right number
    of parameters), and a subclass must not override ``__call__`` without
    overriding ``kernel`` too: both backends compute from the kernel, so such an
    override would be silently ignored.

    Raises
    ------
    TypeError
        Naming ``name`` and what is missing or malformed.
    """
    if not isinstance(value, Nonlinearity):
        raise TypeError(f"{name} must be a Nonlinearity, got {value!r}")
    cls = type(value)
    kernel_owner = next(c for c in cls.__mro__ if "kernel" in c.__dict__)
    call_owner = next(c for c in cls.__mro__ if "__call__" in c.__dict__)
    if call_owner is not kernel_owner and issubclass(call_owner, kernel_owner) \
            and kernel_owner is not Nonlinearity:
        raise TypeError(
            f"{name}: {cls.__name__} overrides __call__ but not kernel(); pwlcomp simulates "
            "an actuator from kernel() on both backends, so override kernel() too (or "
            "subclass Nonlinearity and provide kernel())")
    try:
        k = value.kernel()
    except NotImplementedError as exc:
        raise TypeError(f"{name}: {exc}") from None
    if not isinstance(k, ActuatorKernel):
        raise TypeError(f"{name}: {cls.__name__}.kernel() must return an ActuatorKernel, "
                        f"got {k!r}")
    _check_kernel_shape(f"{name}.kernel()", k, N_PARAMS)
    if k.kind == PLAY and value.nstates != 1:
        raise TypeError(f"{name}: a play kernel needs nstates == 1, got {value.nstates!r}")
    if len(value.state_names) != value.nstates:
        raise TypeError(f"{name}: {cls.__name__}.state_names must name its "
                        f"{value.nstates} state(s), got {value.state_names!r}")
    return value


def _check_kernel_shape(where, k, n_params) -> None:
    if not isinstance(k.kind, numbers.Integral) or int(k.kind) not in n_params:
        raise TypeError(f"{where}.kind must be one of {sorted(n_params)}, got {k.kind!r}")
    arrays = {f: np.asarray(getattr(k, f)) for f in ("knots", "values", "slopes", "params")}
    for f, a in arrays.items():
        if a.ndim != 1 or a.dtype != np.float64:
            raise TypeError(f"{where}.{f} must be a 1-d float64 array, got {a!r}")
    nk = arrays["knots"].shape[0]
    if arrays["values"].shape[0] != nk or arrays["slopes"].shape[0] != nk + 1:
        raise TypeError(f"{where}: needs len(values) == len(knots) and len(slopes) == "
                        f"len(knots) + 1, got {nk}, {arrays['values'].shape[0]}, "
                        f"{arrays['slopes'].shape[0]}")
    if arrays["params"].shape[0] != n_params[int(k.kind)]:
        raise TypeError(f"{where}.params must have {n_params[int(k.kind)]} element(s) for "
                        f"kind {k.kind}, got {arrays['params'].shape[0]}")


def check_inverse_kernel(model: Nonlinearity) -> InverseKernel:
    """``model.inverse_kernel()``, checked like :func:`check_actuator` checks a kernel."""
    k = model.inverse_kernel()
    if not isinstance(k, InverseKernel):
        raise TypeError(f"{type(model).__name__}.inverse_kernel() must return an "
                        f"InverseKernel, got {k!r}")
    _check_kernel_shape(f"{type(model).__name__}.inverse_kernel()", k, N_INVERSE_PARAMS)
    return k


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


def _values_at_breakpoints(breakpoints, slopes) -> np.ndarray:
    """``P(b_i)`` for every breakpoint: :func:`_integral_from_zero` at each, in O(K).

    Accumulated outward from 0, segment by segment (the quadratic loop took 2.5 s
    for 3 000 breakpoints). Right of zero the sums are the same, term for term, as
    ``_integral_from_zero``'s; left of it they are added from 0 outward (the last
    bit may differ).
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


def relative_factors(rng, spread, size):
    """Relative factors ``1 + spread * U[-1, 1]`` (all > 0 for spread < 1).

    Parameters
    ----------
    rng : numpy.random.Generator
    spread : float
        Half-width of the relative spread, in ``[0, 1)``.
    size : int
        How many factors.

    Returns
    -------
    numpy.ndarray
    """
    return 1.0 + spread * rng.uniform(-1.0, 1.0, size=size)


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
        return ActuatorKernel(STATIC_MAP, *_arrays(self._b, self._values, self._s, ()))

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(knots, values, slopes)`` as float arrays, for :func:`pwl_map`."""
        k = self.kernel()
        return k.knots, k.values, k.slopes

    # -- evaluation --------------------------------------------------------
    def inverse(self, T):
        """The exact inverse ``u = P^{-1}(T)`` (a right-inverse for subclasses)."""
        arr = _real_array("T", T)
        k = self.inverse_kernel()
        out = inverse_map(arr, k.knots, k.values, k.slopes, k.params[0], k.params[1])
        return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)

    def slope(self, u):
        """``dP/du``; at a breakpoint the slope of the segment to its right."""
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
        """
        ur = _v.real("ur", ur)
        ul = _v.real("ul", ul)
        if not ur > 0:
            raise ValueError(f"ur must be > 0, got {ur!r}")
        if not ul < 0:
            raise ValueError(f"ul must be < 0, got {ul!r}")
        return cls((ul, 0.0, ur), (ml2, ml1, mr1, mr2))

    def describe(self) -> str:
        """``breakpoints [...], slopes [...]``."""
        return f"breakpoints {list(self.breakpoints)}, slopes {list(self.slopes)}"

    def scaled(self, scale: float) -> PiecewiseLinear:
        scale = _v.real("scale", scale, positive=True)
        return PiecewiseLinear(self.breakpoints, [m * scale for m in self.slopes])

    def perturbed(self, rng, spread_slopes, spread_breakpoints, max_tries=1000):
        """Each slope and breakpoint scaled by its own factor in ``1 ± spread``.

        Signs are kept (a breakpoint at 0 stays at 0); a draw whose breakpoints
        would change order is drawn again.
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
        """The right-inverse: a jump from ``left`` to ``right`` as ``T`` crosses 0."""
        return InverseKernel(STATIC_MAP, *_arrays(
            (0.0,), (0.0,), (1.0 / self.slope_left, 1.0 / self.slope_right),
            (self.left, self.right)))

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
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
        """The map itself: the identity inside the limits, the demand clipped outside."""
        knots, values, slopes = self.kernel_arrays()
        return InverseKernel(STATIC_MAP, *_arrays(knots, values, slopes, (0.0, 0.0)))

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """The limits drawn (no slope to draw: unit slope between them)."""
        fb = relative_factors(rng, spread_breakpoints, 2)
        return replace(self, lower=float(self.lower * fb[0]), upper=float(self.upper * fb[1]))


@dataclass(frozen=True)
class Backlash(Nonlinearity):
    """Backlash of total ``width`` (in ``u``) and ``slope``, memory as an ODE state.

    The output is ``T = clamp(m, slope (u - width/2), slope (u + width/2))``
    and the memory ``m`` (the block's state) obeys
    ``dm/dt = (T - m) / time_constant``. The output is exact whenever
    ``m`` is inside the band; when ``u`` drives the band past ``m``, ``m``
    follows within ``time_constant``, so a reversal is seen at most
    ``time_constant`` late. No Python-side memory: trial steps of the solver
    cannot corrupt it. Calling the model (``bl(u)``) is a ``TypeError``: its
    output depends on the memory; use :meth:`output`.

    Parameters
    ----------
    width : float
        Total play, ``> 0`` (in units of ``u``).
    slope : float
        Gain while in contact, ``> 0``.
    initial_output : float
        The memory at ``t = 0``; must lie in the play at ``u = 0``.
    time_constant : float
        ``> 0``: how fast the memory follows once in contact (s).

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
    state_names = ("m",)
    inverse_needs_rate = True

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

    # -- the interface ---------------------------------------------------
    def kernel(self) -> ActuatorKernel:
        return ActuatorKernel(PLAY, *_arrays((), (), (self.slope,),
                                             (self.width / 2, self.slope, self.time_constant)))

    def inverse_kernel(self) -> InverseKernel:
        """The right-inverse ``T/slope + (width/2) sgn(rate)``, smoothed by
        :data:`BACKLASH_INVERSE_DELTA`."""
        return InverseKernel(PLAY, *_arrays((), (), (self.slope,),
                                            (self.width / 2, self.slope,
                                             BACKLASH_INVERSE_DELTA)))

    def initial_state(self) -> np.ndarray:
        return np.array([self.initial_output])

    def rest_output_bound(self) -> float:
        return abs(self.initial_output)

    def scaled(self, scale: float) -> Backlash:
        scale = _v.real("scale", scale, positive=True)
        return Backlash(self.width, self.slope * scale, self.initial_output,
                        self.time_constant)

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """The width plays the part of the breakpoints."""
        fb = relative_factors(rng, spread_breakpoints, 1)
        fs = relative_factors(rng, spread_slopes, 1)
        width, slope = float(self.width * fb[0]), float(self.slope * fs[0])
        y0 = min(max(self.initial_output, -slope * width / 2), slope * width / 2)
        return replace(self, width=width, slope=slope, initial_output=float(y0))

    # -- evaluation --------------------------------------------------------
    def output(self, memory, u):
        """``T`` for memory ``m`` and input ``u``."""
        return float(backlash_output(_v.real("memory", memory), _v.real("u", u),
                                     self.width / 2, self.slope))

    def rate(self, memory, u):
        """``dm/dt``."""
        return float(backlash_rate(_v.real("memory", memory), _v.real("u", u),
                                   self.width / 2, self.slope, self.time_constant))

    def inverse(self, T, rate=0.0, delta=0.0):
        """Right-inverse ``T/slope + (width/2) sgn(rate)`` (needs the direction)."""
        return float(backlash_inverse(_v.real("T", T), _v.real("rate", rate),
                                      self.width / 2, self.slope,
                                      _v.real("delta", delta, nonnegative=True)))


#: the ideal actuator ``T = u`` (mode ``"linear"``)
IDEAL = PiecewiseLinear((), (1.0,))


def _real_array(name: str, x) -> np.ndarray:
    """``x`` as a float array; strings, None, bools and objects are a TypeError."""
    arr = np.asarray(x)
    if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
        raise TypeError(f"{name} must be a real number or an array of real numbers, "
                        f"got {x!r}")
    return arr.astype(float, copy=False)


def _evaluate(x, knots, values, slopes):
    arr = _real_array("u", x)
    out = pwl_map(arr, knots, values, slopes)
    return float(out) if arr.ndim == 0 else np.asarray(out, dtype=float)
