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

    The base class takes no parameters; a subclass is usually a frozen,
    validated dataclass (:class:`PiecewiseLinear`, :class:`DeadZone`,
    :class:`Saturation`, :class:`Backlash`), whose fields
    :meth:`to_dict` and the TOML files of :mod:`pwlcomp.config` use.

    Examples
    --------
    >>> from pwlcomp import DeadZone
    >>> dz = DeadZone(-0.15, 0.2)
    >>> isinstance(dz, Nonlinearity), dz.nstates, dz.segment_slopes()
    (True, 0, (1.0, 0.0, 1.0))
    """

    #: number of states of the actuator block (its memory)
    nstates = 0
    #: names of those states
    state_names: tuple[str, ...] = ()

    # -- what both backends need ----------------------------------------
    def kernel(self) -> ActuatorKernel:
        """The :class:`ActuatorKernel` that both backends evaluate.

        Returns
        -------
        ActuatorKernel
            A static piecewise-linear map or a play (see
            :mod:`pwlcomp.actuator_kernels`).

        Raises
        ------
        NotImplementedError
            In the base class: a subclass must provide it.
        """
        raise NotImplementedError(
            f"{type(self).__name__} must provide kernel() -> pwlcomp.nonlinearity."
            "ActuatorKernel (a piecewise-linear map or a play) to be simulated")

    def inverse_kernel(self) -> InverseKernel:
        """The fixed inverse model of mode ``"inverse"`` (:class:`InverseKernel`).

        By default the exact inverse of a static map whose slopes are all
        positive: the map with knots and values swapped and slopes inverted.

        Returns
        -------
        InverseKernel

        Raises
        ------
        TypeError
            If the model has no inverse: its kernel is not a static map, or a
            slope is not positive (subclasses such as :class:`DeadZone` and
            :class:`Saturation` override this with a right-inverse).
        """
        k = self.kernel()
        if k.kind != STATIC_MAP or not np.all(k.slopes > 0):
            raise TypeError(f"{type(self).__name__} has no inverse model (mode 'inverse')")
        return InverseKernel(STATIC_MAP, *_arrays(k.values, k.knots, 1.0 / k.slopes,
                                                  (0.0, 0.0)))

    #: True if the inverse needs the rate of its demand (backlash: the direction)
    inverse_needs_rate = False

    def initial_state(self) -> np.ndarray:
        """The block's initial state (``nstates`` values).

        Returns
        -------
        numpy.ndarray
            Zeros in the base class (an empty array for a static model).
        """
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
        """The slope of every segment (the gains the linear loop can see).

        Returns
        -------
        tuple of float
            Left to right, one per entry of :attr:`segments`.
        """
        return tuple(float(m) for _, _, m in self.segments)

    def rest_output_bound(self) -> float:
        """Largest ``|T|`` the actuator can hold with ``u = 0`` (0 for a static map).

        Returns
        -------
        float
            ``0.0`` in the base class (``P(0) = 0``).
        """
        return 0.0

    # -- copies ------------------------------------------------------------
    def scaled(self, scale: float) -> Nonlinearity:
        """A copy with every slope multiplied by ``scale`` (worn gearing).

        Parameters
        ----------
        scale : float
            The factor on every slope, ``> 0``.

        Returns
        -------
        Nonlinearity
            The scaled copy.

        Raises
        ------
        TypeError
            In the base class (and in :class:`DeadZone`, :class:`Saturation`):
            the model cannot be scaled.
        """
        raise TypeError(f"{type(self).__name__} cannot be scaled (ActuatorChange.scaled); "
                        "give the changed actuator explicitly")

    def perturbed(self, rng, spread_slopes: float, spread_breakpoints: float) -> Nonlinearity:
        """A Monte Carlo draw around this actuator (see :func:`pwlcomp.draw_configs`).

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes : float
            Relative half-width of the factor on each slope, in ``[0, 1)``.
        spread_breakpoints : float
            Relative half-width of the factor on each breakpoint (or width).

        Returns
        -------
        Nonlinearity
            A new model of the same kind.

        Raises
        ------
        TypeError
            In the base class: the model does not support draws.
        """
        raise TypeError(f"cannot draw around an actuator of type {type(self).__name__}")

    def compatible_with(self, other: Nonlinearity) -> bool:
        """Whether ``other`` can replace this one mid-run (same kind of kernel and states).

        Parameters
        ----------
        other : Nonlinearity
            The candidate replacement (an :class:`~pwlcomp.ActuatorChange`).

        Returns
        -------
        bool
            True if both kernels are of the same kind and the state names agree.
        """
        return (self.kernel().kind == other.kernel().kind
                and self.state_names == other.state_names)

    # -- evaluation -------------------------------------------------------
    def __call__(self, u):
        """``T = P(u)``: a float for a scalar, an array for an array (static models).

        Parameters
        ----------
        u : float or array_like
            Input(s), real numbers.

        Returns
        -------
        float or numpy.ndarray
            ``P(u)``.

        Raises
        ------
        TypeError
            For a model with memory (its output depends on its state), or a
            ``u`` that is not real (a string, ``None``, a bool).
        """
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
        """Plain-data form (for JSON reports and TOML round trips).

        Returns
        -------
        dict
            ``{"kind": <class name>, <field>: <value>, ...}`` over the
            dataclass fields, tuples as lists. (It reads the dataclass fields,
            so a subclass that is not a dataclass must override it.)

        Examples
        --------
        >>> from pwlcomp import DeadZone
        >>> DeadZone(-0.15, 0.2).to_dict()
        {'kind': 'DeadZone', 'left': -0.15, 'right': 0.2, 'slope_left': 1.0, 'slope_right': 1.0}
        """
        out = {"kind": type(self).__name__}
        out.update({f.name: getattr(self, f.name) for f in fields(self)})  # type: ignore[arg-type]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    # -- describing functions and sector (python-control's interface) -------
    # Generic: each asks the kernel and dispatches on its kind (pwlcomp.descfcn,
    # pwlcomp.sectors), so a new actuator kind with one of the kernels gets them.
    def describing_function(self, A):
        """Closed-form describing function ``N(A)`` (complex), python-control's method.

        ``control.describing_function(actuator, A)`` calls it, so
        ``describing_function_response`` and ``describing_function_plot``
        take a pwlcomp actuator directly. See
        :func:`pwlcomp.descfcn.actuator_describing_function`.

        Raises
        ------
        ValueError
            For an amplitude ``<= 0`` or not finite.
        NotImplementedError
            For a kernel kind without a closed form (python-control then
            integrates numerically).
        """
        from .descfcn import actuator_describing_function

        return actuator_describing_function(self, A)

    def mean_output(self, A, bias=0.0):
        """Mean (DC) output for the input ``bias + A sin θ``.

        See :func:`pwlcomp.descfcn.actuator_mean_output`; every finite bias is
        in the domain (the maps extend linearly), a non-finite one is a
        ``ValueError``.
        """
        from .descfcn import actuator_mean_output

        return actuator_mean_output(self, A, bias)

    def biased_describing_function(self, A, bias):
        """``(N0, N1)``, the dual-input describing function for ``bias + A sin θ``.

        See :func:`pwlcomp.descfcn.biased_describing_function` (which takes
        ``(nl, bias, amplitude)``: mind the order).
        """
        from .descfcn import biased_describing_function

        return biased_describing_function(self, bias, A)

    def sector(self) -> tuple[float, float]:
        """``(k1, k2)`` with ``k1 <= P(σ)/σ <= k2`` for ``σ ≠ 0`` (a static map).

        See :func:`pwlcomp.sectors.map_sector`.

        Raises
        ------
        TypeError
            For an actuator with memory (a play): it lies in no sector.
        ValueError
            For a map without one (identically zero, ``P(σ)/σ < 0``
            somewhere, ``P(0) != 0``).
        """
        k = self.kernel()
        if k.kind != STATIC_MAP:
            raise TypeError(
                f"{type(self).__name__} has memory: its output depends on its state, so it "
                "lies in no sector (the circle and Popov criteria need a static map; "
                "pwlcomp.predict_limit_cycles handles it)")
        from .sectors import map_sector

        return map_sector(k.knots, k.values, k.slopes)


def check_actuator(name: str, value) -> Nonlinearity:
    """Return ``value`` if it is an actuator both backends can simulate identically.

    It must be a :class:`Nonlinearity` whose :meth:`~Nonlinearity.kernel` gives
    well-formed data (a known kind, array lengths that match, the right number
    of parameters), and a subclass must not override ``__call__`` without
    overriding ``kernel`` too: both backends compute from the kernel, so such an
    override would be silently ignored.

    Parameters
    ----------
    name : str
        The argument's name, for the error message.
    value : object
        The candidate actuator.

    Returns
    -------
    Nonlinearity
        ``value`` itself.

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
    """``model.inverse_kernel()``, checked like :func:`check_actuator` checks a kernel.

    Parameters
    ----------
    model : Nonlinearity
        The assumed actuator model of mode ``"inverse"``.

    Returns
    -------
    InverseKernel

    Raises
    ------
    TypeError
        If the model has no inverse, or its inverse kernel is malformed.
    """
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


def relative_factors(rng, spread, size):
    """Relative factors ``1 + spread * U[-1, 1]`` (all > 0 for spread < 1).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of the draw (``size`` uniform numbers are taken from it).
    spread : float
        Half-width of the relative spread, in ``[0, 1)``.
    size : int
        How many factors.

    Returns
    -------
    numpy.ndarray
        ``size`` factors in ``[1 - spread, 1 + spread)``.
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
        values = np.array([_integral_from_zero(x, b, s) for x in b], dtype=float)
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
            Of kind :data:`~pwlcomp.actuator_kernels.STATIC_MAP`.
        """
        return ActuatorKernel(STATIC_MAP, *_arrays(self._b, self._values, self._s, ()))

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(knots, values, slopes)`` as float arrays, for :func:`pwl_map`.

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
        return PiecewiseLinear(self.breakpoints, [m * scale for m in self.slopes])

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

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real or not positive, or an
        ``initial_output`` outside the play (``|initial_output| >
        slope * width / 2``).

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
        """A play: ``params = (width / 2, slope, time_constant)``.

        Returns
        -------
        ActuatorKernel
            Of kind :data:`~pwlcomp.actuator_kernels.PLAY`.
        """
        return ActuatorKernel(PLAY, *_arrays((), (), (self.slope,),
                                             (self.width / 2, self.slope, self.time_constant)))

    def inverse_kernel(self) -> InverseKernel:
        """The right-inverse ``T/slope + (width/2) sgn(rate)``, smoothed by
        :data:`BACKLASH_INVERSE_DELTA`.

        Returns
        -------
        InverseKernel
            Of kind :data:`~pwlcomp.actuator_kernels.PLAY`, ``params =
            (width / 2, slope, BACKLASH_INVERSE_DELTA)``.
        """
        return InverseKernel(PLAY, *_arrays((), (), (self.slope,),
                                            (self.width / 2, self.slope,
                                             BACKLASH_INVERSE_DELTA)))

    def initial_state(self) -> np.ndarray:
        """The memory at ``t = 0``.

        Returns
        -------
        numpy.ndarray
            ``[initial_output]``.
        """
        return np.array([self.initial_output])

    def rest_output_bound(self) -> float:
        """The output a backlash holds at rest: ``|initial_output|``.

        Returns
        -------
        float
        """
        return abs(self.initial_output)

    def scaled(self, scale: float) -> Backlash:
        """A copy whose slope is multiplied by ``scale`` (the width is kept).

        Parameters
        ----------
        scale : float
            The factor on the slope, ``> 0``.

        Returns
        -------
        Backlash

        Raises
        ------
        TypeError, ValueError
            If ``scale`` is not a positive real, or the initial output no
            longer lies in the play of the scaled copy.
        """
        scale = _v.real("scale", scale, positive=True)
        return Backlash(self.width, self.slope * scale, self.initial_output,
                        self.time_constant)

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """Width and slope drawn; the width plays the part of the breakpoints.

        The initial output is clipped into the drawn play.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes, spread_breakpoints : float
            Relative half-widths of the factors on the slope and on the width,
            in ``[0, 1)``.

        Returns
        -------
        Backlash
        """
        fb = relative_factors(rng, spread_breakpoints, 1)
        fs = relative_factors(rng, spread_slopes, 1)
        width, slope = float(self.width * fb[0]), float(self.slope * fs[0])
        y0 = min(max(self.initial_output, -slope * width / 2), slope * width / 2)
        return replace(self, width=width, slope=slope, initial_output=float(y0))

    # -- evaluation --------------------------------------------------------
    def output(self, memory, u):
        """``T`` for memory ``m`` and input ``u``.

        Parameters
        ----------
        memory : float
            The memory ``m`` (the block's state).
        u : float
            The input.

        Returns
        -------
        float
            :func:`~pwlcomp.actuator_kernels.backlash_output`.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real.
        """
        return float(backlash_output(_v.real("memory", memory), _v.real("u", u),
                                     self.width / 2, self.slope))

    def rate(self, memory, u):
        """``dm/dt`` for memory ``m`` and input ``u``.

        Parameters
        ----------
        memory : float
            The memory ``m``.
        u : float
            The input.

        Returns
        -------
        float
            :func:`~pwlcomp.actuator_kernels.backlash_rate`: 0 inside the play.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real.
        """
        return float(backlash_rate(_v.real("memory", memory), _v.real("u", u),
                                   self.width / 2, self.slope, self.time_constant))

    def inverse(self, T, rate=0.0, delta=0.0):
        """Right-inverse ``T/slope + (width/2) sgn(rate)`` (needs the direction).

        Parameters
        ----------
        T : float
            The demanded output.
        rate : float
            ``dT/dt``: its sign says which side of the play must be in contact
            (0 gives ``T/slope``, the middle of the play, with the exact sign).
        delta : float
            Width of the smooth sign ``tanh(rate / delta)``, ``>= 0``; 0 is the
            exact sign.

        Returns
        -------
        float
            ``u``.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real, or ``delta < 0``.

        Examples
        --------
        >>> Backlash(0.1, slope=2.0).inverse(1.0, rate=1.0)
        0.55
        """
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
