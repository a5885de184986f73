"""Frequency conditions as polynomials in ``x = ω²``: no frequency grid.

Every condition of the circle and Popov criteria (:mod:`pwlcomp.circle_popov`)
and the phase crossovers of the limit-cycle search (:mod:`pwlcomp.limit_cycles`)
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

__all__ = ["popov_polynomials", "even_odd", "mirror", "real_nonneg_roots", "value_at_inf",
           "inf_rational", "positive_on_halfline", "hurwitz", "omega_scale", "safety_grid"]

#: a root of a real polynomial counts as real when |Im| <= this times (1 + |Re|)
REAL_ROOT_TOL = 1e-7


def even_odd(p_high):
    """``p(jω) = E(ω²) + jω O(ω²)``: ``(E, O)`` as low-first coefficient arrays."""
    c = np.asarray(p_high, dtype=float)[::-1]          # low-first
    k = np.arange(c.size)
    sign = np.where((k // 2) % 2 == 0, 1.0, -1.0)      # j^k = (-1)^(k//2) (· j if odd)
    even = (c * sign)[0::2]
    odd = (c * sign)[1::2]
    return (even if even.size else np.zeros(1)), (odd if odd.size else np.zeros(1))


def mirror(p_high):
    """Coefficients (highest first) of ``p(-s)``."""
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
    """The real roots ``x >= 0`` of a polynomial, increasing (``REAL_ROOT_TOL``)."""
    p = np.trim_zeros(np.asarray(p_low, dtype=float), "b")
    if p.size <= 1:
        return np.zeros(0)
    r = np.roots(p[::-1])
    real = r[np.abs(r.imag) <= REAL_ROOT_TOL * (1.0 + np.abs(r.real))].real
    return np.sort(real[real >= 0.0])


def value_at_inf(P, Q):
    """``lim_{x→∞} P(x)/Q(x)`` (``±inf`` if P has the higher degree)."""
    P = np.trim_zeros(np.asarray(P, dtype=float), "b")
    Q = np.trim_zeros(np.asarray(Q, dtype=float), "b")
    if P.size == 0 or P.size < Q.size:
        return 0.0
    if P.size == Q.size:
        return float(P[-1] / Q[-1])
    return math.copysign(math.inf, P[-1] * Q[-1])


def inf_rational(P, Q, x_grid):
    """``(inf, x_at)`` of ``P(x)/Q(x)`` over ``x ∈ [0, ∞]`` (``x_at = inf`` at the limit)."""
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
    """``R(x) > 0`` for every ``x >= 0`` (including ``x -> ∞``), by its real roots."""
    R = np.trim_zeros(np.asarray(R, dtype=float), "b")
    if R.size == 0 or R[0] <= 0.0 or R[-1] <= 0.0:
        return False
    return real_nonneg_roots(R).size == 0


def hurwitz(p_high) -> tuple[bool, np.ndarray]:
    """``(every root in the open left half-plane, the roots)``."""
    r = np.roots(np.asarray(p_high, dtype=float))
    return bool(np.all(r.real < 0.0)), r


def omega_scale(num, den) -> float:
    """The geometric mean of the nonzero pole and zero magnitudes (1 if none)."""
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    return float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0


def safety_grid(num, den):
    """A log grid of x = ω² spanning 1e-4 ω_min .. 1e4 ω_max (a safety net only)."""
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(2 * math.log10(lo * 1e-4), 2 * math.log10(hi * 1e4), 400)
