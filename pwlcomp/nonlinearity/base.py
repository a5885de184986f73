"""The actuator interface: :class:`Nonlinearity`, and the checks a model must pass.

See :mod:`pwlcomp.nonlinearity` for the overview.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import fields

import numpy as np

from .describing import (
    actuator_describing_function,
    actuator_mean_output,
    biased_describing_function,
)
from .kernels import (
    N_INVERSE_PARAMS,
    N_PARAMS,
    PLAY,
    STATIC_MAP,
    ActuatorKernel,
    InverseKernel,
    pwl_map,
)
from .kernels import as_arrays as _arrays
from .sectors import map_sector

__all__ = ["Nonlinearity", "check_actuator", "check_inverse_kernel", "relative_factors"]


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
    :meth:`to_dict` and the TOML files of :mod:`pwlcomp.params.toml` use.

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
            :mod:`pwlcomp.nonlinearity.kernels`).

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
    # Generic: each asks the kernel and dispatches on its kind (pwlcomp.nonlinearity.descfcn,
    # pwlcomp.nonlinearity.sectors), so a new actuator kind with one of the kernels gets them.
    def describing_function(self, A):
        """Closed-form describing function ``N(A)`` (complex), python-control's method.

        ``control.describing_function(actuator, A)`` calls it, so
        ``describing_function_response`` and ``describing_function_plot``
        take a pwlcomp actuator directly. See
        :func:`pwlcomp.nonlinearity.describing.actuator_describing_function`.

        Parameters
        ----------
        A : float or array_like
            Amplitude(s) of the sinusoidal input, ``> 0``; ``NaN`` gives
            ``NaN``, as python-control's own nonlinearities do: its
            ``describing_function_response`` refines a crossing with ``N = 0``
            (``-1/N`` infinite: an amplitude inside a dead zone or the play)
            at a ``NaN`` amplitude, and then reports no intersection.

        Returns
        -------
        complex or numpy.ndarray
            ``N(A)``, the first-harmonic gain (real for a static map).

        Raises
        ------
        ValueError
            For an amplitude ``<= 0`` or infinite.
        NotImplementedError
            For a kernel kind without a closed form (python-control then
            integrates numerically).
        """
        if isinstance(A, numbers.Real) and not isinstance(A, bool) and math.isnan(A):
            return complex(math.nan, math.nan)
        if isinstance(A, np.ndarray) and A.dtype.kind == "f" and np.isnan(A).any():
            out = np.full(A.shape, complex(math.nan, math.nan))
            ok = ~np.isnan(A)
            out[ok] = actuator_describing_function(self, A[ok])
            return out
        return actuator_describing_function(self, A)

    def mean_output(self, A, bias=0.0):
        """Mean (DC) output for the input ``bias + A sin θ``.

        See :func:`pwlcomp.nonlinearity.describing.actuator_mean_output`; every finite bias is
        in the domain (the maps extend linearly), a non-finite one is a
        ``ValueError``.

        Parameters
        ----------
        A : float or array_like
            Amplitude(s), ``> 0``.
        bias : float
            The input's mean.

        Returns
        -------
        float or numpy.ndarray

        Raises
        ------
        ValueError
            For an amplitude ``<= 0`` or a non-finite amplitude or bias.
        """
        return actuator_mean_output(self, A, bias)

    def biased_describing_function(self, A, bias):
        """``(N0, N1)``, the dual-input describing function for ``bias + A sin θ``.

        See :func:`pwlcomp.nonlinearity.describing.biased_describing_function` (which takes
        ``(nl, bias, amplitude)``: mind the order).

        Parameters
        ----------
        A : float or array_like
            Amplitude(s), ``> 0``.
        bias : float
            The input's mean.

        Returns
        -------
        (N0, N1)
            The DC gain and the first-harmonic gain.

        Raises
        ------
        ValueError
            For an amplitude ``<= 0`` or a non-finite amplitude or bias.
        """
        return biased_describing_function(self, bias, A)

    def sector(self) -> tuple[float, float]:
        """``(k1, k2)`` with ``k1 <= P(σ)/σ <= k2`` for ``σ ≠ 0`` (a static map).

        See :func:`pwlcomp.nonlinearity.sectors.map_sector`.

        Returns
        -------
        (float, float)
            ``(k1, k2)`` (``k2`` may be ``inf``).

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
