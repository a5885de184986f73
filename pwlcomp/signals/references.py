"""Reference signals ``w_d(t)`` (the desired velocity θ̇_d) and their derivatives.

The paper does not state its references' amplitudes or periods; pwlcomp uses
``w_d = sin t`` and a ±1 square wave of period 10 s starting at +1
(:readme:`What the paper leaves open, and what pwlcomp uses`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .._jit import jitable

__all__ = [
    "Reference",
    "Sine",
    "Square",
    "FunctionReference",
    "make_reference",
    "REFERENCE_NAMES",
    "reference_kernel",
    "compiled_kernel",
    "step_breaks",
    "breaks_of",
]

SINE, SQUARE = 0, 1
#: number of parameters of each compiled reference kind
_N_PARAMS = {SINE: 2, SQUARE: 2}


@jitable
def reference_kernel(code, rp, t):
    """``(w_d, dw_d)`` of a built-in reference (``code``: 0 sine, 1 square).

    Parameters
    ----------
    code : int
        0: the sine ``rp[0] sin(rp[1] t)``; any other code: the square wave of
        amplitude ``rp[0]`` and period ``rp[1]`` (:func:`compiled_kernel`
        admits only 0 and 1).
    rp : tuple of float or numpy.ndarray
        The two parameters: ``(amplitude, frequency)`` or ``(amplitude,
        period)``.
    t : float
        Time (s).

    Returns
    -------
    (float, float)
        ``w_d(t)`` and its derivative (0 for the square wave, between jumps).

    Examples
    --------
    >>> [float(v) for v in reference_kernel(1, (2.0, 10.0), 6.0)]
    [-2.0, 0.0]
    """
    if code == 0:
        return rp[0] * np.sin(rp[1] * t), rp[0] * rp[1] * np.cos(rp[1] * t)
    phase = t - rp[1] * np.floor(t / rp[1])
    return (rp[0] if phase < 0.5 * rp[1] else -rp[0]), 0.0


class Reference:
    """A reference: ``ref(t) -> (w_d, dw_d)``; ``breaks(t_end)`` lists its jumps.

    The base class of :class:`Sine`, :class:`Square` and
    :class:`FunctionReference`; it takes no parameters. A subclass provides
    ``__call__`` (a pure function of ``t``: the solver calls it at trial times
    in any order) and, if its signal jumps, :meth:`breaks`, so that the fused
    backend integrates up to each jump instead of across it. ``kernel``
    (class attribute) is ``None`` for a reference evaluated in Python.
    """

    #: (code, params) for the compiled kernel, or None for a Python callable
    kernel: tuple[int, tuple[float, ...]] | None = None
    name = "custom"

    def __call__(self, t: float) -> tuple[float, float]:
        """``(w_d, dw_d)`` at time ``t``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        (float, float)
            The desired velocity and its derivative.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def breaks(self, t_end: float) -> list[float]:
        """Times in ``(0, t_end)`` where the reference jumps (none by default).

        Parameters
        ----------
        t_end : float
            End of the run (s).

        Returns
        -------
        list of float
            Increasing jump times; empty for a continuous reference.
        """
        return []


def step_breaks(time: float, t_end: float) -> list[float]:
    """A signal that jumps once, at ``time``: its breaks in a run of ``t_end`` seconds.

    Parameters
    ----------
    time : float
        When it jumps (s).
    t_end : float
        End of the run (s).

    Returns
    -------
    list of float
        ``[time]`` if ``0 < time < t_end``, else empty.

    Examples
    --------
    >>> step_breaks(2.0, 5.0), step_breaks(5.0, 5.0)
    ([2.0], [])
    """
    return [time] if 0.0 < time < t_end else []


def breaks_of(signal, t_end: float) -> list[float]:
    """The times in ``(0, t_end)`` where ``signal`` jumps: its ``breaks``, or none.

    Any signal of a loop (a reference, a disturbance, an actuator change) may
    tell where it is discontinuous by a method ``breaks(t_end)``; a signal
    without one (a plain callable, ``None``) never jumps.

    Parameters
    ----------
    signal : object or None
        The signal.
    t_end : float
        End of the run (s).

    Returns
    -------
    list of float

    Examples
    --------
    >>> breaks_of(Square(period=4.0), 10.0), breaks_of(None, 10.0)
    ([2.0, 4.0, 6.0, 8.0], [])
    """
    breaks = getattr(signal, "breaks", None)
    return list(breaks(t_end)) if signal is not None and callable(breaks) else []


@dataclass(frozen=True)
class Sine(Reference):
    """``w_d = amplitude · sin(frequency · t)`` (frequency in rad/s).

    Parameters
    ----------
    amplitude : float
        Any finite real (1 by default, the paper's ``sin t``).
    frequency : float
        In rad/s, ``> 0`` (1 by default).

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real, or a frequency ``<= 0``.

    Examples
    --------
    >>> Sine(2.0, 0.5)(0.0)
    (0.0, 1.0)
    """

    amplitude: float = 1.0
    frequency: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _v.real("Sine.amplitude", self.amplitude))
        object.__setattr__(
            self, "frequency", _v.real("Sine.frequency", self.frequency, positive=True)
        )

    name = "sine"

    @property
    def kernel(self):
        """``(SINE, (amplitude, frequency))``, or ``None`` for a subclass that
        overrides ``__call__`` (it is then evaluated in Python on both backends)."""
        if type(self).__call__ is not Sine.__call__:
            return None
        return SINE, (self.amplitude, self.frequency)

    def __call__(self, t):
        """``(amplitude sin(frequency t), amplitude frequency cos(frequency t))``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        (float, float)
            ``w_d`` and ``dw_d``.
        """
        # its own parameters, not self.kernel: a subclass that overrides
        # __call__ has kernel None and may still call super().__call__
        v, d = reference_kernel(SINE, (self.amplitude, self.frequency), t)
        return float(v), float(d)


@dataclass(frozen=True)
class Square(Reference):
    """``+amplitude`` for the first half of each ``period``, ``-amplitude`` after.

    Parameters
    ----------
    amplitude : float
        Any finite real (1 by default).
    period : float
        In s, ``> 0`` (10 by default: jumps at 5, 10, 15 s).

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real, or a period ``<= 0``.

    Examples
    --------
    >>> sq = Square()
    >>> sq(0.0), sq(5.0), sq.breaks(20.0)
    ((1.0, 0.0), (-1.0, 0.0), [5.0, 10.0, 15.0])
    """

    amplitude: float = 1.0
    period: float = 10.0

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _v.real("Square.amplitude", self.amplitude))
        object.__setattr__(
            self, "period", _v.real("Square.period", self.period, positive=True)
        )

    name = "square"

    @property
    def kernel(self):
        """``(SQUARE, (amplitude, period))``, or ``None`` for a subclass that
        overrides ``__call__`` (it is then evaluated in Python on both backends)."""
        if type(self).__call__ is not Square.__call__:
            return None
        return SQUARE, (self.amplitude, self.period)

    def __call__(self, t):
        """``(±amplitude, 0)``: ``+`` on ``[k period, (k + 1/2) period)``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        (float, float)
            ``w_d`` and ``dw_d = 0``.
        """
        v, d = reference_kernel(SQUARE, (self.amplitude, self.period), t)
        return float(v), float(d)

    def breaks(self, t_end):
        """Every half period in ``(0, t_end)``.

        Parameters
        ----------
        t_end : float
            End of the run (s).

        Returns
        -------
        list of float
            The jump times.
        """
        half = 0.5 * self.period
        n = math.ceil(t_end / half)
        return [k * half for k in range(1, n) if k * half < t_end]


class FunctionReference(Reference):
    """Wrap a callable ``t -> w_d``; ``derivative`` defaults to a central difference.

    Each value is checked: a non-number or a non-finite value raises at once
    (``TypeError`` / ``ValueError``) instead of poisoning the simulation, and
    so does a ``TypeError``/``ValueError`` raised by the callable (named as
    such). It is tried at ``t = 0`` on construction. Inside
    :func:`pwlcomp.simulate` any failure mid-run is a ``SimulationError``.

    Parameters
    ----------
    func : callable
        ``t -> w_d``, returning a real number (or a one-element array).
    derivative : callable, optional
        ``t -> dw_d``; by default a central difference of ``func`` with step
        ``1e-6 max(1, |t|)``.
    name : str
        Its name in responses and reports (``resp.reference``).

    Raises
    ------
    TypeError
        If ``func`` or ``derivative`` is not callable, ``name`` is not a
        string, or ``func(0.0)`` does not return a real number (or raises a
        ``TypeError`` itself).
    ValueError
        If ``func(0.0)`` is not finite, or raises anything but a
        ``TypeError`` (named in the message).

    Examples
    --------
    >>> ref = FunctionReference(lambda t: 3.0 * t, name="ramp")
    >>> w_d, dw_d = ref(2.0)
    >>> w_d, round(dw_d, 6)
    (6.0, 3.0)
    """

    def __init__(self, func: Callable[[float], float], derivative=None, name="custom"):
        if not callable(func):
            raise TypeError(f"reference must be 'sine', 'square' or callable, got {func!r}")
        if derivative is not None and not callable(derivative):
            raise TypeError(f"derivative must be callable or None, got {derivative!r}")
        if not isinstance(name, str):
            raise TypeError(f"name must be a str, got {name!r}")
        self.func, self.derivative, self.name = func, derivative, name
        try:  # fail early on a callable that returns garbage or raises
            self(0.0)
        except (TypeError, ValueError):
            raise
        except Exception as exc:  # noqa: BLE001 - a bad input, whatever the user code raised
            raise ValueError(f"reference(0.0) raised {type(exc).__name__}: {exc}") from exc

    def _value(self, t, f=None):
        which = "reference" if f is None or f is self.func else "derivative"
        f = self.func if f is None else f
        try:
            v = f(t)
        except (TypeError, ValueError) as exc:  # e.g. a callable that takes no argument
            raise type(exc)(f"{which}({t!r}) raised {type(exc).__name__}: {exc}") from exc
        f = _v.real_or_none(v)
        if f is None:
            raise TypeError(f"{which}({t!r}) must return a real number, got {v!r}")
        if not math.isfinite(f):
            raise ValueError(f"{which}({t!r}) must be finite, got {v!r}")
        return f

    def __call__(self, t):
        """``(func(t), derivative(t))``, each value checked.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        (float, float)
            ``w_d`` and ``dw_d``.

        Raises
        ------
        TypeError, ValueError
            If a value is not a finite real, or the callable raises one of these.
        """
        v = self._value(t)
        if self.derivative is not None:
            return v, self._value(t, self.derivative)
        h = 1e-6 * max(1.0, abs(t))
        return v, (self._value(t + h) - self._value(t - h)) / (2 * h)

    def __repr__(self):
        return f"FunctionReference({self.func!r})"


REFERENCE_NAMES = ("sine", "square")


def compiled_kernel(ref) -> tuple[int, tuple[float, ...]] | None:
    """``ref.kernel`` checked for the compiled code: ``(code, params)`` or ``None``.

    ``None`` means "evaluate ``ref(t)`` in Python" (a callable, or a subclass
    that overrides ``__call__``). A kernel with an unknown code or the wrong
    number of parameters would make compiled code read out of bounds: it is
    refused.

    Parameters
    ----------
    ref : Reference or callable
        The reference (anything without a ``kernel`` attribute gives ``None``).

    Returns
    -------
    tuple or None
        ``(code, params)`` with ``params`` a tuple of floats, or ``None``.

    Raises
    ------
    TypeError
        For a malformed ``kernel``.

    Examples
    --------
    >>> compiled_kernel(Sine(2.0, 3.0))
    (0, (2.0, 3.0))
    """
    kernel = getattr(ref, "kernel", None)
    if kernel is None:
        return None
    name = f"{type(ref).__name__}.kernel"
    try:
        code, params = kernel
        params = tuple(_v.real(f"{name} parameter", v) for v in params)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be (code, params) with finite real params or None, "
                        f"got {kernel!r}: {exc}") from None
    if isinstance(code, bool) or code not in _N_PARAMS:
        raise TypeError(f"{name}: unknown code {code!r}; known: {sorted(_N_PARAMS)}")
    if len(params) != _N_PARAMS[code]:
        raise TypeError(f"{name}: code {code} takes {_N_PARAMS[code]} parameters, got "
                        f"{len(params)}: {kernel!r}")
    return int(code), params


def make_reference(spec) -> Reference:
    """``'sine'``, ``'square'``, a :class:`Reference` or a callable -> Reference.

    Parameters
    ----------
    spec : str, Reference or callable
        ``'sine'`` (:class:`Sine` ``()``), ``'square'`` (:class:`Square`
        ``()``), a reference (returned as it is) or ``t -> w_d`` (wrapped in a
        :class:`FunctionReference`).

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        For an unknown name (the message lists the known ones).
    TypeError
        For anything else that is not callable.
    """
    if isinstance(spec, Reference):
        return spec
    if isinstance(spec, str):
        if spec == "sine":
            return Sine()
        if spec == "square":
            return Square()
        raise ValueError(
            f"unknown reference {spec!r}; use one of {', '.join(REFERENCE_NAMES)} "
            "or a callable t -> w_d"
        )
    return FunctionReference(spec)
