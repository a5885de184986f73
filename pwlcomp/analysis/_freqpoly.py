"""Frequency conditions as polynomials in ``x = ω²``: no frequency grid.

Every condition of the circle and Popov criteria (:mod:`pwlcomp.analysis.absolute`)
and the phase crossovers of the limit-cycle search (:mod:`pwlcomp.analysis.cycles`)
is the sign of a real rational function of ``x = ω²``:
``Re[(1 + jωq) G_T(jω)] = (A(x) + q B(x)) / Q(x)`` (:func:`popov_polynomials`),
so positivity on ``x >= 0`` is checked by real roots, and an infimum over
``ω`` comes from the stationary points of the rational function (and
``x = 0``, ``x -> ∞``; a 400-point log grid over ``[1e-4 ω_min, 1e4 ω_max]``
of the pole/zero magnitudes, :func:`safety_grid`, is evaluated as well, as a
safety net against an inaccurate root). Coefficients are lowest power first
(``numpy.polynomial.polynomial``) unless a name says ``_high``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import polynomial as npoly

__all__ = [
    "popov_polynomials",
    "even_odd",
    "mirror",
    "real_nonneg_roots",
    "value_at_inf",
    "inf_rational",
    "positive_on_halfline",
    "hurwitz",
    "omega_scale",
    "safety_grid",
]

#: a root of a real polynomial counts as real when |Im| <= this times (1 + |Re|)
REAL_ROOT_TOL = 1e-7


def even_odd(p_high):
    """``p(jω) = E(ω²) + jω O(ω²)``: ``(E, O)`` as low-first coefficient arrays.

    Parameters
    ----------
    p_high : array_like
        Real coefficients of ``p(s)``, highest power first.

    Returns
    -------
    E, O : numpy.ndarray
        The coefficients of ``E(x)`` and ``O(x)``, ``x = ω²``, lowest power
        first; ``[0.0]`` for a part without a term (``O`` of a constant, both
        of an empty ``p_high``).

    Examples
    --------
    ``p(s) = s² + 2s + 3``: ``p(jω) = (3 - ω²) + jω · 2``.

    >>> E, O = even_odd([1.0, 2.0, 3.0])
    >>> E.tolist(), O.tolist()
    ([3.0, -1.0], [2.0])
    """
    c = np.asarray(p_high, dtype=float)[::-1]          # low-first
    k = np.arange(c.size)
    sign = np.where((k // 2) % 2 == 0, 1.0, -1.0)      # j^k = (-1)^(k//2) (· j if odd)
    even = (c * sign)[0::2]
    odd = (c * sign)[1::2]
    return (even if even.size else np.zeros(1)), (odd if odd.size else np.zeros(1))


def mirror(p_high):
    """Coefficients (highest first) of ``p(-s)``.

    Parameters
    ----------
    p_high : array_like
        Real coefficients of ``p(s)``, highest power first.

    Returns
    -------
    numpy.ndarray
        The coefficients of ``p(-s)``, highest power first (float): the
        coefficient of ``s^k`` times ``(-1)^k``.

    Examples
    --------
    >>> mirror([1.0, 2.0, 3.0]).tolist()        # s² + 2s + 3 -> s² - 2s + 3
    [1.0, -2.0, 3.0]
    """
    p = np.asarray(p_high, dtype=float)
    n = p.size - 1
    return p * np.array([(-1.0) ** (n - i) for i in range(p.size)])


def popov_polynomials(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, Q`` with ``Re[(1 + jωq) G(jω)] = (A(ω²) + q B(ω²)) / Q(ω²)``.

    ``G = num/den`` (highest power first). A simple pole at ``s = 0`` is
    divided out exactly (the critical case): then ``G = num / (s d0)`` and
    ``A = O0, B = E0, Q = |d0|²`` with ``num(jω) d0(-jω) = E0 + jω O0``.
    Otherwise ``A = E, B = -x O, Q = |den|²`` with
    ``num(jω) den(-jω) = E + jω O``.

    Parameters
    ----------
    num, den : sequence of float
        Numerator and denominator, highest power first.

    Returns
    -------
    A, B, Q : numpy.ndarray
        Coefficients, lowest power of ``x = ω²`` first
        (``numpy.polynomial.polynomial`` convention).

    Raises
    ------
    ValueError
        If the arrays are not numeric.

    Examples
    --------
    ``G = 1/(s + 1)``: ``Re[(1 + jωq)/(1 + jω)] = (1 + q ω²)/(1 + ω²)``.

    >>> A, B, Q = popov_polynomials([1.0], [1.0, 1.0])
    >>> A.tolist(), B.tolist(), Q.tolist()
    ([1.0], [0.0, 1.0], [1.0, 1.0])
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    if den[-1] == 0.0:  # pole at 0: deflate it
        d0 = den[:-1]
        E0, O0 = even_odd(np.polymul(num, mirror(d0)))
        Q, _ = even_odd(np.polymul(d0, mirror(d0)))
        return O0, E0, Q
    E, Od = even_odd(np.polymul(num, mirror(den)))
    Q, _ = even_odd(np.polymul(den, mirror(den)))
    return E, -npoly.polymulx(Od), Q


def real_nonneg_roots(p_low):
    """The real roots ``x >= 0`` of a polynomial, increasing (``REAL_ROOT_TOL``).

    A root counts as real when ``|Im| <= REAL_ROOT_TOL · (1 + |Re|)``; its
    real part is returned. Zero coefficients of the highest powers are
    dropped first.

    Parameters
    ----------
    p_low : array_like
        Real coefficients, lowest power first.

    Returns
    -------
    numpy.ndarray
        The real parts of the real roots with ``Re >= 0``, increasing, a
        multiple root repeated; empty for a constant or zero polynomial.

    Examples
    --------
    ``x² - 3x + 2 = (x - 1)(x - 2)``, and ``x² - x - 2 = (x + 1)(x - 2)``:

    >>> real_nonneg_roots([2.0, -3.0, 1.0]).round(9).tolist()
    [1.0, 2.0]
    >>> real_nonneg_roots([-2.0, -1.0, 1.0]).round(9).tolist()
    [2.0]
    """
    p = np.trim_zeros(np.asarray(p_low, dtype=float), "b")
    if p.size <= 1:
        return np.zeros(0)
    r = np.roots(p[::-1])
    real = r[np.abs(r.imag) <= REAL_ROOT_TOL * (1.0 + np.abs(r.real))].real
    return np.sort(real[real >= 0.0])


def value_at_inf(P, Q):
    """``lim_{x→∞} P(x)/Q(x)`` (``±inf`` if P has the higher degree).

    Parameters
    ----------
    P, Q : array_like
        Numerator and denominator, lowest power first (zero coefficients of
        the highest powers are dropped); ``Q`` must not be identically zero.

    Returns
    -------
    float
        ``0.0`` if ``P`` is zero or of lower degree than ``Q``, the ratio of
        the leading coefficients for equal degrees, else ``±inf`` with the
        sign of their product.

    Examples
    --------
    >>> value_at_inf([1.0, 2.0], [3.0, 4.0]), value_at_inf([1.0], [1.0, 1.0])
    (0.5, 0.0)
    >>> value_at_inf([0.0, -1.0], [1.0])
    -inf
    """
    P = np.trim_zeros(np.asarray(P, dtype=float), "b")
    Q = np.trim_zeros(np.asarray(Q, dtype=float), "b")
    if P.size == 0 or P.size < Q.size:
        return 0.0
    if P.size == Q.size:
        return float(P[-1] / Q[-1])
    return math.copysign(math.inf, P[-1] * Q[-1])


def inf_rational(P, Q, x_grid):
    """``(inf, x_at)`` of ``P(x)/Q(x)`` over ``x ∈ [0, ∞]`` (``x_at = inf`` at the limit).

    The candidates are ``x = 0``, the stationary points (the real roots
    ``x >= 0`` of ``P'Q - PQ'``, :func:`real_nonneg_roots`), the points of
    ``x_grid`` and the limit ``x -> ∞`` (:func:`value_at_inf`), which wins
    only if it is strictly smaller than every other value.

    Parameters
    ----------
    P, Q : numpy.ndarray
        Numerator and denominator, lowest power first (arrays: their
        ``size`` is read). ``Q`` is assumed to have no root on ``x >= 0``
        (a ``|den(jω)|²``).
    x_grid : numpy.ndarray
        Further points ``x >= 0`` to evaluate (:func:`safety_grid`).

    Returns
    -------
    inf : float
        The smallest value found.
    x_at : float
        Where it is attained (``math.inf`` for the limit).

    Examples
    --------
    ``(x² - 2x + 2) / 1`` has its minimum 1 at ``x = 1``; ``1 / (1 + x)``
    approaches its infimum 0 at ``x -> ∞``:

    >>> inf_rational(np.array([2.0, -2.0, 1.0]), np.array([1.0]), np.array([3.0]))
    (1.0, 1.0)
    >>> inf_rational(np.array([1.0]), np.array([1.0, 1.0]), np.array([1.0]))
    (0.0, inf)
    """
    dP = npoly.polyder(P) if P.size > 1 else np.zeros(1)
    dQ = npoly.polyder(Q) if Q.size > 1 else np.zeros(1)
    crit = real_nonneg_roots(npoly.polysub(npoly.polymul(dP, Q), npoly.polymul(P, dQ)))
    xs = np.concatenate(([0.0], crit, x_grid))
    vals = npoly.polyval(xs, P) / npoly.polyval(xs, Q)
    i = int(np.argmin(vals))
    v_inf = value_at_inf(P, Q)
    if v_inf < vals[i]:
        return v_inf, math.inf
    return float(vals[i]), float(xs[i])


def positive_on_halfline(R) -> bool:
    """``R(x) > 0`` for every ``x >= 0`` (including ``x -> ∞``), by its real roots.

    True when ``R(0) > 0``, the leading coefficient is ``> 0`` and ``R`` has
    no real root ``x >= 0`` (:func:`real_nonneg_roots`, to ``REAL_ROOT_TOL``).

    Parameters
    ----------
    R : array_like
        Real coefficients, lowest power first (zero coefficients of the
        highest powers are dropped).

    Returns
    -------
    bool
        False as well for the zero polynomial.

    Examples
    --------
    >>> positive_on_halfline([1.0, -1.0, 1.0])      # 1 - x + x²
    True
    >>> positive_on_halfline([2.0, -3.0, 1.0])      # (x - 1)(x - 2)
    False
    """
    R = np.trim_zeros(np.asarray(R, dtype=float), "b")
    if R.size == 0 or R[0] <= 0.0 or R[-1] <= 0.0:
        return False
    return real_nonneg_roots(R).size == 0


def hurwitz(p_high) -> tuple[bool, np.ndarray]:
    """``(every root in the open left half-plane, the roots)``.

    Parameters
    ----------
    p_high : array_like
        Real coefficients of the polynomial, highest power first.

    Returns
    -------
    stable : bool
        Every root has a real part ``< 0`` (True for a constant).
    roots : numpy.ndarray
        The roots, from ``numpy.roots``.

    Examples
    --------
    >>> hurwitz([1.0, 3.0, 2.0])[0], hurwitz([1.0, -1.0])[0]     # s² + 3s + 2, s - 1
    (True, False)
    """
    r = np.roots(np.asarray(p_high, dtype=float))
    return bool(np.all(r.real < 0.0)), r


def omega_scale(num, den) -> float:
    """The geometric mean of the nonzero pole and zero magnitudes (1 if none).

    Parameters
    ----------
    num, den : sequence of float
        Numerator and denominator of the transfer function, highest power
        first.

    Returns
    -------
    float
        A frequency scale (rad/s) of the transfer function; 1.0 when it has
        no nonzero pole or zero.

    Examples
    --------
    >>> round(omega_scale([1.0], [1.0, 11.0, 10.0]), 6)   # poles -1, -10: sqrt(10)
    3.162278
    >>> omega_scale([1.0], [1.0, 0.0])
    1.0
    """
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    return float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0


def safety_grid(num, den):
    """A log grid of x = ω² spanning 1e-4 ω_min .. 1e4 ω_max (a safety net only).

    Parameters
    ----------
    num, den : sequence of float
        Numerator and denominator of the transfer function, highest power
        first. ``ω_min`` and ``ω_max`` are the smallest and largest nonzero
        pole and zero magnitudes (both 1 when there is none).

    Returns
    -------
    numpy.ndarray
        400 values of ``x``, logarithmically spaced from ``(1e-4 ω_min)²`` to
        ``(1e4 ω_max)²``.

    Examples
    --------
    >>> x = safety_grid([1.0], [1.0, 1.0])              # pole -1
    >>> x.size, float(x[0]), float(x[-1])
    (400, 1e-08, 100000000.0)
    """
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(2 * math.log10(lo * 1e-4), 2 * math.log10(hi * 1e4), 400)
