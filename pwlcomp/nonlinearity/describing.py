"""The describing function of any actuator: ask its kernel, use the closed form.

:func:`actuator_describing_function`, :func:`actuator_mean_output`,
:func:`biased_describing_function` and :func:`actuator_zero_mean_bias` take an
actuator, ask it for its :meth:`~pwlcomp.Nonlinearity.kernel` and dispatch on
the kernel's kind to the closed forms of :mod:`pwlcomp.nonlinearity.descfcn`
(static maps, the play). A kind without a closed form raises
``NotImplementedError`` (on which python-control falls back to its numerical
integral).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as _v
from .descfcn import (
    _amplitude,
    _bias,
    _out,
    backlash_describing_function,
    pwl_biased_describing_function,
    pwl_describing_function,
    pwl_mean_output,
    zero_mean_bias,
)
from .kernels import PLAY, STATIC_MAP

__all__ = ["actuator_describing_function", "actuator_mean_output", "biased_describing_function",
           "actuator_zero_mean_bias"]


# --------------------------------------------------------------------------
# a pwlcomp actuator: ask its kernel, dispatch on the kind
# --------------------------------------------------------------------------
def _kernel_of(actuator):
    """``actuator.kernel()``; a clear TypeError for an object without one."""
    kernel = getattr(actuator, "kernel", None)
    if not callable(kernel):
        raise TypeError(f"actuator must be a pwlcomp Nonlinearity (an object with kernel()), "
                        f"got {actuator!r}")
    return kernel()


def _no_closed_form(actuator, k, what):
    # NotImplementedError: python-control's describing_function then falls back
    # to its numerical integral (for a memoryless actuator)
    return NotImplementedError(f"{type(actuator).__name__}: no closed-form {what} for "
                               f"kernel kind {k.kind!r}")


def actuator_describing_function(actuator, amplitude) -> complex | np.ndarray:
    """The closed-form describing function of a pwlcomp actuator.

    Asks the actuator for its kernel and dispatches on the kind: a static
    map's first-harmonic gain (:func:`pwl_describing_function`, real) or a
    play's (:func:`backlash_describing_function`, with its phase lag). This
    is what :meth:`pwlcomp.Nonlinearity.describing_function` returns, and so
    what ``control.describing_function(actuator, A)`` returns.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity
        Any actuator (``PiecewiseLinear``, ``DeadZone``, ``Saturation``,
        ``Backlash`` or a new kind with one of these kernels).
    amplitude : float or array_like
        ``A > 0``, finite.

    Returns
    -------
    complex or numpy.ndarray of complex
        python-control's convention ``(b1 + j a1) / A``.

    Raises
    ------
    TypeError
        If ``actuator`` has no ``kernel()``.
    NotImplementedError
        For a kernel kind without a closed form.
    ValueError
        For an amplitude that is ``<= 0`` or not finite.

    Examples
    --------
    >>> from pwlcomp import Backlash, Saturation
    >>> actuator_describing_function(Saturation(-1.0, 1.0), 1.0)
    (1+0j)
    >>> actuator_describing_function(Backlash(1.0), 0.4)
    0j
    """
    k = _kernel_of(actuator)
    if k.kind == PLAY:
        return backlash_describing_function(k.params[0], k.params[1], amplitude)
    if k.kind == STATIC_MAP:
        n = pwl_describing_function(k.knots, k.values, k.slopes, amplitude)
        return complex(n) if np.ndim(n) == 0 else np.asarray(n, dtype=complex)
    raise _no_closed_form(actuator, k, "describing function")


def actuator_mean_output(actuator, amplitude, bias=0.0) -> float | np.ndarray:
    """Mean (DC) output of a pwlcomp actuator driven by ``u = bias + A sin θ``.

    A static map: :func:`pwl_mean_output`. A play (backlash) is
    shift-equivariant: the bias moves its band with it, so its periodic
    output is ``slope · bias`` plus the zero-mean output of ``A sin θ``; the
    mean is ``slope · bias`` for every amplitude above the half width. Below
    it the output holds whatever value it had (anywhere in its play); the
    centre of those values, ``slope · bias``, is returned.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity
    amplitude : float or array_like
        ``A > 0``, finite.
    bias : float or array_like
        ``b``, finite (every finite bias is inside the domain: the maps are
        defined on all of ℝ); broadcast against ``amplitude``.

    Returns
    -------
    float or numpy.ndarray

    Raises
    ------
    TypeError, NotImplementedError, ValueError
        As :func:`actuator_describing_function`; also for a non-finite bias.

    Examples
    --------
    >>> from pwlcomp import Backlash, PiecewiseLinear
    >>> round(actuator_mean_output(PiecewiseLinear.from_paper(), 2.0), 4)
    0.5901
    >>> actuator_mean_output(Backlash(0.4, slope=2.0), 1.0, 0.25)
    0.5
    """
    k = _kernel_of(actuator)
    if k.kind == PLAY:
        A, b = np.broadcast_arrays(_amplitude(amplitude), _bias(bias))
        return _out(k.params[1] * b, A.ndim == 0)
    if k.kind == STATIC_MAP:
        return pwl_mean_output(k.knots, k.values, k.slopes, amplitude, bias)
    raise _no_closed_form(actuator, k, "mean output")


def biased_describing_function(nl, bias, amplitude) -> tuple:
    """Dual-input describing function ``(N0, N1)`` of an actuator for ``u = bias + A sin θ``.

    ``N0`` is the DC gain (mean output / bias; at ``bias = 0`` its
    derivative, see :func:`pwl_biased_describing_function`), ``N1`` the
    first-harmonic gain with the bias present. A static map's ``N1`` is real;
    a play's is complex (:func:`backlash_describing_function`) and does not
    depend on the bias, and its ``N0`` is its slope.

    Note the argument order, the issue's: ``(nl, bias, amplitude)``. The
    method :meth:`pwlcomp.Nonlinearity.biased_describing_function` takes
    ``(A, bias)``, like ``describing_function(A)`` and ``mean_output(A, bias)``.

    Parameters
    ----------
    nl : pwlcomp.Nonlinearity
        The actuator.
    bias : float or array_like
        ``b``, finite; broadcast against ``amplitude``.
    amplitude : float or array_like
        ``A > 0``, finite.

    Returns
    -------
    N0, N1 : float (complex for N1 of a play) or numpy.ndarray

    Raises
    ------
    TypeError, NotImplementedError, ValueError
        As :func:`actuator_mean_output`.

    Examples
    --------
    The paper's map driven around ``b = 0.5`` with ``A = 2`` leans on its
    steep right side: the DC gain is well above the first-harmonic gain.

    >>> from pwlcomp import PiecewiseLinear
    >>> n0, n1 = biased_describing_function(PiecewiseLinear.from_paper(), 0.5, 2.0)
    >>> round(n0, 4), round(n1, 4)
    (2.3978, 1.3)
    """
    k = _kernel_of(nl)
    if k.kind == PLAY:
        A, _ = np.broadcast_arrays(_amplitude(amplitude), _bias(bias))
        n1 = backlash_describing_function(k.params[0], k.params[1], A)
        return _out(np.full(A.shape, k.params[1]), A.ndim == 0), n1
    if k.kind == STATIC_MAP:
        return pwl_biased_describing_function(k.knots, k.values, k.slopes, amplitude, bias)
    raise _no_closed_form(nl, k, "biased describing function")


def actuator_zero_mean_bias(actuator, amplitude, dc_gain: float = math.inf) -> float:
    """The bias at which an oscillation of amplitude ``A`` balances at DC (any actuator).

    :func:`zero_mean_bias` for a static map; 0 for a play, whose mean output
    ``slope · b`` balances ``b + G(0) slope b = 0`` only at ``b = 0``.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity
    amplitude : float
        ``A > 0``.
    dc_gain : float
        ``G(0) >= 0``; ``math.inf`` for an integrator.

    Returns
    -------
    float

    Raises
    ------
    TypeError, NotImplementedError, ValueError
        As :func:`zero_mean_bias` and :func:`actuator_describing_function`.

    Examples
    --------
    >>> from pwlcomp import Backlash
    >>> actuator_zero_mean_bias(Backlash(0.2), 1.0)
    0.0
    """
    k = _kernel_of(actuator)
    if k.kind == PLAY:
        _v.real("amplitude", amplitude, positive=True)
        _v.real("dc_gain", dc_gain, nonnegative=True, finite=False)
        return 0.0
    if k.kind == STATIC_MAP:
        return zero_mean_bias(k.knots, k.values, k.slopes, amplitude, dc_gain)
    raise _no_closed_form(actuator, k, "DC balance")
