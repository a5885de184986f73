"""Closed-form describing functions of the actuator models.

Pure functions of plain numbers and arrays: the static maps are given by the
kernel arrays ``(knots, values, slopes)`` of an
:class:`~pwlcomp.nonlinearity.kernels.ActuatorKernel` of kind ``STATIC_MAP`` (the
same arrays :func:`~pwlcomp.nonlinearity.kernels.pwl_map` evaluates), the
backlash by the half width and slope of a ``PLAY`` kernel. The functions of
:mod:`pwlcomp.nonlinearity.describing`
(:func:`~pwlcomp.nonlinearity.describing.actuator_describing_function`,
:func:`~pwlcomp.nonlinearity.describing.biased_describing_function`, ...) take
an actuator, ask it for its :meth:`~pwlcomp.Nonlinearity.kernel` and dispatch
on the kernel's kind; :class:`pwlcomp.Nonlinearity` offers python-control's
describing-function interface with one-line methods on top of them::

    def describing_function(self, A):          # on every pwlcomp actuator
        return actuator_describing_function(self, A)

``control.describing_function(F, A)`` calls ``F.describing_function(A)``
whenever ``F`` has that method (python-control 0.10.2, ``descfcn.py``), so
``ct.describing_function``, ``ct.describing_function_response`` and
``ct.describing_function_plot`` take a pwlcomp actuator directly. A kernel
kind without a closed form raises ``NotImplementedError``, on which
python-control falls back to its numerical integral. That numerical path
(``try_method=False``) calls the actuator: fine for a static map; a
:class:`~pwlcomp.Backlash` refuses a call (its memory is an ODE state, never
a Python attribute), and python-control's own
``friction_backlash_nonlinearity`` is the memoryful play to integrate instead
(``slope * F(u)`` with ``b = width``; the tests do so).

This module sits below :mod:`pwlcomp.nonlinearity` (it imports only the
kernels and the validators), so the actuator classes can call it.

The mathematics
---------------
A continuous piecewise-linear map with knots ``c_k``, segment slopes
``m_0 .. m_K`` and ``P(c_0) = v_0`` is a line plus ramps::

    P(u) = v_0 + m_0 (u - c_0) + sum_k (m_{k+1} - m_k) r(u - c_k),   r(x) = max(x, 0)

For ``u = b + A sin(theta)`` each ramp is ``A r(sin(theta) - x_k)`` with
``x_k = (c_k - b) / A``, whose mean and first sine harmonic are, for
``|x| < 1`` (clipped to the outer values for ``|x| >= 1``)::

    g0(x) = mean r(sin - x)                = (sqrt(1 - x²) - x acos(x)) / pi
    g1(x) = (1/pi) ∫ r(sin - x) sin dθ     = (acos(x) - x sqrt(1 - x²)) / pi

(``g0 = 0, g1 = 0`` for ``x >= 1``; ``g0 = -x, g1 = 1`` for ``x <= -1``.) Hence::

    mean output  = v_0 + m_0 (b - c_0) + A sum_k d_k g0(x_k)
    N1 = b1 / A  = m_0 + sum_k d_k g1(x_k),        d_k = m_{k+1} - m_k

A static single-valued map has no cosine harmonic (``P(b + A sin θ)`` is
symmetric about ``θ = π/2``), so python-control's complex describing function
``(b1 + j a1) / A`` is the real number ``N1``. For an asymmetric map (the
paper's) the output also has a DC part, the *mean output*; python-control's
``describing_function`` ignores it, :func:`biased_describing_function` and
:func:`pwl_mean_output` return it.

The domain question: these maps are defined on all of ℝ (the outer segments
extend linearly), so no finite bias is "outside the domain" (the documented
answer: a bias beyond the outer knots sees the outer segments); a NaN or
infinite bias, and an amplitude that is ``<= 0`` or not finite, is a
``ValueError`` naming the argument.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .. import _validate as _v

__all__ = [
    "pwl_describing_function",
    "pwl_mean_output",
    "pwl_biased_describing_function",
    "incremental_dc_gain",
    "zero_mean_bias",
    "backlash_describing_function",
    "check_kernel_arrays",
]


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------
def _real_array(name: str, value, *, positive: bool) -> np.ndarray:
    """``value`` (a real or an array of reals) as a float array, every element checked."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return np.asarray(_v.real(name, value, positive=positive), dtype=float)
    arr = np.asarray(value)
    if arr.dtype == bool or arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a real number or an array of reals, got {value!r}")
    arr = arr.astype(float)
    bad = ~np.isfinite(arr) | ((arr <= 0) if positive else False)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f"{name}[{', '.join(map(str, idx))}]" if idx else name
        need = "finite and > 0" if positive else "finite"
        raise ValueError(f"{where} must be {need}, got {float(arr[idx])!r}")
    return arr


def _amplitude(value) -> np.ndarray:
    return _real_array("amplitude", value, positive=True)


def _bias(value) -> np.ndarray:
    return _real_array("bias", value, positive=False)


def check_kernel_arrays(knots, values, slopes):
    """Check ``(knots, values, slopes)`` and return them as float arrays.

    The arrays of a static map's kernel
    (:class:`~pwlcomp.nonlinearity.kernels.ActuatorKernel`): ``K`` knots, the
    map's values there and the ``K + 1`` segment slopes. Continuity is
    checked to a relative ``1e-9``: ``values[i] - values[i-1]`` must equal
    ``slopes[i] * (knots[i] - knots[i-1])``.

    Parameters
    ----------
    knots : sequence of float
        The ``K`` breakpoints, strictly increasing (``K = 0`` allowed: a
        line).
    values : sequence of float
        The map at the knots, ``K`` values.
    slopes : sequence of float
        The ``K + 1`` segment slopes, leftmost first.

    Returns
    -------
    knots, values, slopes : numpy.ndarray
        The three as float arrays.

    Raises
    ------
    TypeError
        For non-numeric sequences (:func:`pwlcomp._validate.real_sequence`).
    ValueError
        For a NaN or infinite element, mismatched lengths, knots that do not
        increase strictly, or values that make the map discontinuous.

    Examples
    --------
    >>> c, v, m = check_kernel_arrays([-0.6, 0.0, 0.7], [-0.42, 0.0, 0.7],
    ...                               [0.5, 0.7, 1.0, 2.0])      # the paper's map
    >>> v.tolist(), m.size
    ([-0.42, 0.0, 0.7], 4)
    """
    c = np.asarray(_v.real_sequence("knots", knots), dtype=float)
    v = np.asarray(_v.real_sequence("values", values), dtype=float)
    m = np.asarray(_v.real_sequence("slopes", slopes, min_length=1), dtype=float)
    if m.size != c.size + 1:
        raise ValueError(
            f"slopes must have len(knots) + 1 = {c.size + 1} element(s), got {m.size}"
        )
    if v.size != c.size:
        raise ValueError(f"values must have len(knots) = {c.size} element(s), got {v.size}")
    for i in range(1, c.size):
        if not c[i] > c[i - 1]:
            raise ValueError(
                f"knots must be strictly increasing, got knots[{i - 1}] = {c[i - 1]!r} "
                f">= knots[{i}] = {c[i]!r}"
            )
    # continuity: consecutive values differ by the slope times the knot spacing
    for i in range(1, c.size):
        jump = v[i] - v[i - 1] - m[i] * (c[i] - c[i - 1])
        scale = abs(v[i]) + abs(v[i - 1]) + abs(m[i] * (c[i] - c[i - 1]))
        if abs(jump) > 1e-9 * max(scale, 1.0):
            raise ValueError(
                f"values must make the map continuous: values[{i}] - values[{i - 1}] "
                f"= {v[i] - v[i - 1]!r} but slopes[{i}] * (knots[{i}] - knots[{i - 1}]) "
                f"= {m[i] * (c[i] - c[i - 1])!r}"
            )
    return c, v, m


def _out(x, scalar: bool):
    return float(x) if scalar else np.asarray(x, dtype=float)


# --------------------------------------------------------------------------
# ramp harmonics (the whole closed form rests on these two)
# --------------------------------------------------------------------------
def _g0(x):
    """Mean of ``max(sin θ - x, 0)`` over a period."""
    xc = np.clip(x, -1.0, 1.0)
    inner = (np.sqrt(1.0 - xc * xc) - xc * np.arccos(xc)) / math.pi
    return np.where(x >= 1.0, 0.0, np.where(x <= -1.0, -x, inner))


def _g1(x):
    """``(1/π) ∫ max(sin θ - x, 0) sin θ dθ`` over a period."""
    xc = np.clip(x, -1.0, 1.0)
    return (np.arccos(xc) - xc * np.sqrt(1.0 - xc * xc)) / math.pi


def _gd(x):
    """``-dg0/dx``: the fraction of a period with ``sin θ > x``."""
    return np.arccos(np.clip(x, -1.0, 1.0)) / math.pi


def _terms(c, m, A, b):
    """``x_k`` (last axis k) and ``d_k`` for amplitude/bias arrays ``A``, ``b``."""
    d = np.diff(m)
    x = (c - b[..., None]) / A[..., None]
    return x, d


# --------------------------------------------------------------------------
# static piecewise-linear maps
# --------------------------------------------------------------------------
def _n1(c, m, A, b):
    if c.size == 0:
        return np.broadcast_to(m[0], A.shape).astype(float)
    x, d = _terms(c, m, A, b)
    return m[0] + np.sum(d * _g1(x), axis=-1)


def _mean(c, v, m, A, b):
    if c.size == 0:
        return m[0] * b
    x, d = _terms(c, m, A, b)
    return v[0] + m[0] * (b - c[0]) + A * np.sum(d * _g0(x), axis=-1)


def _dmean(c, m, A, b):
    if c.size == 0:
        return np.broadcast_to(m[0], A.shape).astype(float)
    x, d = _terms(c, m, A, b)
    return m[0] + np.sum(d * _gd(x), axis=-1)


def pwl_describing_function(knots, values, slopes, amplitude) -> float | np.ndarray:
    """First-harmonic gain ``N(A) = b1 / A`` of a piecewise-linear map, in closed form.

    For ``u = A sin θ`` the output ``P(u)`` has the first sine harmonic
    ``b1 sin θ`` (no cosine harmonic: the map is static and single valued),
    so this is also python-control's complex describing function
    ``(b1 + j a1) / A``, which is real here. The DC part of an asymmetric map
    is not included (see :func:`pwl_mean_output`).

    Parameters
    ----------
    knots : sequence of float
        ``K`` strictly increasing breakpoints (``K >= 0``).
    values : sequence of float
        The map at the knots (``K`` values, consistent with ``slopes``).
    slopes : sequence of float
        ``K + 1`` segment slopes, leftmost first; the outer segments extend
        linearly. Zero slopes (dead zone, saturation) are fine.
    amplitude : float or array_like
        ``A > 0``, finite.

    Returns
    -------
    float or numpy.ndarray
        ``N(A)``, the shape of ``amplitude``.

    Raises
    ------
    TypeError
        For non-numeric input.
    ValueError
        If an amplitude is ``<= 0`` or not finite, or the kernel arrays are
        inconsistent (lengths, ordering, continuity).

    Examples
    --------
    The paper's map: between its inner slopes 0.7 and 1 for ``A <= 0.6``,
    heading for the mean of its outer slopes, ``(0.5 + 2) / 2``, as ``A``
    grows.

    >>> knots, values, slopes = (-0.6, 0.0, 0.7), (-0.42, 0.0, 0.7), (0.5, 0.7, 1.0, 2.0)
    >>> round(pwl_describing_function(knots, values, slopes, 0.5), 12)
    0.85
    >>> np.round(pwl_describing_function(knots, values, slopes, [2.0, 1e6]), 6)
    array([1.069436, 1.25    ])

    A unit saturation gives the textbook ``(2/π)(asin(1/A) + (1/A)√(1 - 1/A²))``:

    >>> a = 2.0
    >>> ref = 2 / np.pi * (np.arcsin(1 / a) + (1 / a) * np.sqrt(1 - 1 / a**2))
    >>> bool(np.isclose(pwl_describing_function((-1, 1), (-1, 1), (0, 1, 0), a), ref))
    True
    """
    c, _, m = check_kernel_arrays(knots, values, slopes)
    A = _amplitude(amplitude)
    return _out(_n1(c, m, A, np.zeros_like(A)), A.ndim == 0)


def pwl_mean_output(knots, values, slopes, amplitude, bias=0.0) -> float | np.ndarray:
    """Mean (DC) output of a piecewise-linear map driven by ``u = bias + A sin θ``.

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays (see :func:`pwl_describing_function`).
    amplitude : float or array_like
        ``A > 0``, finite.
    bias : float or array_like
        ``b``, any finite value (broadcast against ``amplitude``).

    Returns
    -------
    float or numpy.ndarray
        ``(1/2π) ∫ P(b + A sin θ) dθ``.

    Raises
    ------
    TypeError, ValueError
        As :func:`pwl_describing_function`; also for a non-finite bias.

    Examples
    --------
    The paper's map with no bias and ``A = 2`` has a DC offset of about 0.59:
    its right side is steeper than its left.

    >>> round(pwl_mean_output((-0.6, 0, 0.7), (-0.42, 0, 0.7), (0.5, 0.7, 1, 2), 2.0), 4)
    0.5901
    """
    c, v, m = check_kernel_arrays(knots, values, slopes)
    A, b = np.broadcast_arrays(_amplitude(amplitude), _bias(bias))
    return _out(_mean(c, v, m, A, b), A.ndim == 0)


def incremental_dc_gain(knots, values, slopes, amplitude,
                        bias=0.0) -> float | np.ndarray:
    """``d(mean output)/d(bias)``: the gain a slow offset sees through the oscillation.

    It is the slope of :func:`pwl_mean_output` in ``bias``, the average of
    the map's slope along the cycle: ``m_0 + sum_k d_k acos(x_k)/π``.

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays.
    amplitude : float or array_like
        ``A > 0``.
    bias : float or array_like
        ``b`` (finite).

    Returns
    -------
    float or numpy.ndarray

    Raises
    ------
    TypeError, ValueError
        As :func:`pwl_mean_output`.

    Examples
    --------
    A unit saturation at ``A = 2``: the input spends 1/3 of the time inside
    the limits.

    >>> round(incremental_dc_gain((-1, 1), (-1, 1), (0, 1, 0), 2.0), 12)
    0.333333333333
    """
    c, _, m = check_kernel_arrays(knots, values, slopes)
    A, b = np.broadcast_arrays(_amplitude(amplitude), _bias(bias))
    return _out(_dmean(c, m, A, b), A.ndim == 0)


def pwl_biased_describing_function(knots, values, slopes, amplitude, bias) -> tuple:
    """Dual-input describing function ``(N0, N1)`` for ``u = bias + A sin θ``.

    ``N1 = b1 / A`` is the first-harmonic gain with the bias present, and
    ``N0 = mean output / bias`` the DC gain.

    At ``bias = 0`` the ratio is replaced by its derivative, ``N0 =
    d(mean)/d(bias)`` (:func:`incremental_dc_gain`). That is the limit of
    ``mean/bias`` as ``bias -> 0`` whenever the map's mean output vanishes at
    zero bias (every odd map: symmetric dead zone or saturation); for an
    asymmetric map the mean at zero bias is a nonzero offset
    (:func:`pwl_mean_output`), ``mean/bias`` has no finite limit, and the
    derivative is the only finite DC gain there is. So ``N0`` is continuous in
    the bias for odd maps and, for asymmetric ones, differs at ``bias = 0``
    from its neighbours: use :func:`pwl_mean_output` for the offset itself.

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays (see :func:`pwl_describing_function`).
    amplitude : float or array_like
        ``A > 0``, finite.
    bias : float or array_like
        ``b``, finite; broadcast against ``amplitude``.

    Returns
    -------
    N0, N1 : float or numpy.ndarray

    Raises
    ------
    TypeError, ValueError
        For non-numeric input, an amplitude ``<= 0`` or non-finite, a
        non-finite bias, or inconsistent kernel arrays.

    Examples
    --------
    A linear map has ``N0 = N1 = slope``:

    >>> pwl_biased_describing_function((), (), (2.0,), 1.0, 0.3)
    (2.0, 2.0)

    A unit saturation driven around 0.5 by a sinusoid of amplitude 1 clips
    on top only: the mean output is 0.391, so ``N0 = 0.391 / 0.5``:

    >>> n0, n1 = pwl_biased_describing_function((-1, 1), (-1, 1), (0, 1, 0), 1.0, 0.5)
    >>> round(n0, 6), round(n1, 6)
    (0.782004, 0.804499)
    """
    c, v, m = check_kernel_arrays(knots, values, slopes)
    A, b = np.broadcast_arrays(_amplitude(amplitude), _bias(bias))
    n1 = _n1(c, m, A, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        n0 = np.where(b != 0.0, _mean(c, v, m, A, b) / np.where(b != 0.0, b, 1.0),
                      _dmean(c, m, A, b))
    scalar = A.ndim == 0
    return _out(n0, scalar), _out(n1, scalar)


def zero_mean_bias(knots, values, slopes, amplitude, dc_gain: float = math.inf) -> float:
    """The bias ``b`` at which an oscillation of amplitude ``A`` balances at DC.

    The DC loop equation of a Lur'e loop ``σ = -G(s) P(σ)`` with
    ``σ = b + A sin ωt`` is ``b + G(0) mean(b, A) = 0``. With an integrator in
    ``G`` (a PI controller: ``G(0) = ∞``, the default) it is
    ``mean(b, A) = 0``: the integrator moves the bias until the actuator's
    output has no DC part. ``mean`` is nondecreasing in ``b``, so the root is
    unique, except where a flat segment at ``P = 0`` holds the whole cycle:
    then every ``b`` in ``[c_j + A, c_{j+1} - A]`` balances and the middle
    of that interval is returned (its finite end if it is a half line).

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays; the map must take both signs (true of every map
        with ``P(0) = 0`` and a positive slope somewhere on each side).
    amplitude : float
        ``A > 0``.
    dc_gain : float
        ``G(0) >= 0``; ``math.inf`` for an integrator.

    Returns
    -------
    float
        The bias ``b``.

    Raises
    ------
    ValueError
        For a bad amplitude or ``dc_gain``, or a map whose mean cannot reach
        zero (it never changes sign).

    Examples
    --------
    The paper's map needs a negative bias to cancel its DC offset:

    >>> b = zero_mean_bias((-0.6, 0, 0.7), (-0.42, 0, 0.7), (0.5, 0.7, 1, 2), 2.0)
    >>> round(b, 4)
    -0.5438
    >>> abs(pwl_mean_output((-0.6, 0, 0.7), (-0.42, 0, 0.7), (0.5, 0.7, 1, 2), 2.0, b)) < 1e-12
    True
    """
    from scipy.optimize import brentq

    c, v, m = check_kernel_arrays(knots, values, slopes)
    A = float(_v.real("amplitude", amplitude, positive=True))
    g0 = _v.real("dc_gain", dc_gain, nonnegative=True, finite=False)
    if math.isinf(g0):
        # a flat segment at P = 0 that holds the whole cycle balances every bias
        # in [c_j + A, c_{j+1} - A]; only there is the root not unique
        edges = np.concatenate(([-math.inf], c, [math.inf]))
        level = np.concatenate((v[:1], v)) if c.size else np.zeros(1)
        for j in np.flatnonzero(m == 0.0):
            lo, hi = edges[j] + A, edges[j + 1] - A
            if level[j] == 0.0 and lo <= hi:
                return 0.5 * (lo + hi) if math.isfinite(lo + hi) else (
                    lo if math.isfinite(lo) else hi)
    Aa = np.asarray(A)

    def h(b):
        mean = float(_mean(c, v, m, Aa, np.asarray(b)))
        return mean if math.isinf(g0) else b + g0 * mean

    lo = -(A + (float(np.max(np.abs(c))) if c.size else 0.0) + 1.0)
    hi = -lo
    for _ in range(60):
        if h(lo) <= 0.0 <= h(hi):
            return brentq(h, lo, hi, xtol=1e-14, rtol=8 * np.finfo(float).eps)
        lo, hi = 2.0 * lo, 2.0 * hi
    raise ValueError(
        f"the mean output never changes sign for amplitude {A!r}: no bias balances it"
    )


# --------------------------------------------------------------------------
# backlash
# --------------------------------------------------------------------------
def backlash_describing_function(half_width: float, slope: float,
                                 amplitude) -> complex | np.ndarray:
    """Complex describing function of backlash (play), in closed form.

    The play of total width ``2 h`` and slope ``m`` (pwlcomp's
    :class:`~pwlcomp.Backlash` with ``width = 2 h``; python-control's
    ``friction_backlash_nonlinearity(b)`` with ``b = 2 h``, ``m = 1``) driven
    by ``u = A sin θ`` settles to a periodic output; with ``r = 2h/A``::

        N(A) = m [ (1 + f(1 - r)) / 2  -  j (2 r - r²) / π ],   A > h
        N(A) = 0,                                              A <= h

    ``f(x) = (2/π)(asin x + x√(1 - x²)) = 1 - 2 g1(x)`` (the saturation-type
    kernel, computed as such). The negative imaginary part is the
    phase lag of the play: close to -90° just above ``A = h`` (the output is
    a small square-ish wave a quarter period late), falling to 0 as
    ``A -> ∞``, while ``|N|`` rises from 0 to ``m``.

    Parameters
    ----------
    half_width : float
        ``h >= 0`` (``0``: the plain gain ``m``).
    slope : float
        ``m > 0``.
    amplitude : float or array_like
        ``A > 0``, finite.

    Returns
    -------
    complex or numpy.ndarray of complex

    Raises
    ------
    TypeError
        For non-numeric input.
    ValueError
        For a negative half width, a non-positive slope, or an amplitude that
        is ``<= 0`` or not finite.

    Examples
    --------
    >>> n = backlash_describing_function(0.5, 1.0, 2.0)
    >>> round(abs(n), 4), round(float(np.degrees(np.angle(n))), 2)
    (0.8392, -16.53)
    >>> backlash_describing_function(0.5, 1.0, 0.5)
    0j
    """
    h = _v.real("half_width", half_width, nonnegative=True)
    m = _v.real("slope", slope, positive=True)
    A = _amplitude(amplitude)
    with np.errstate(invalid="ignore"):
        r = np.minimum(2.0 * h / A, 2.0)
        re = 1.0 - _g1(1.0 - r)            # (1 + f(1 - r)) / 2, since f = 1 - 2 g1
        im = -(2.0 * r - r * r) / math.pi
    n = np.where(A > h, m * (re + 1j * im), 0.0 + 0.0j)
    return complex(n) if A.ndim == 0 else np.asarray(n, dtype=complex)


