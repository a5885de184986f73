"""Absolute stability and limit cycles of the PI-only loop ``T = P(T_des)``.

The loop as a Lur'e system
--------------------------
With ``w_d = 0`` (and ``T_d = 0``) the uncompensated loop is::

    σ = T_des ──▶ φ = P(·) ──▶ T ──▶ [lag] ──▶ plant ──▶ w ──▶ -C(s) ──▶ σ

    σ = -G(s) φ(σ),   G(s) = C(s) · L(s) · Pl(s)
    C(s) = Kp + Ki/s,   Pl(s) = 1 / (M s + B + Fv),   L(s) = Π 1/(τ_i s + 1)

a negative-feedback loop of the linear ``G`` and the static map ``φ = P``.
``L`` is an optional chain of first-order lags between actuator and plant
(``actuator_lag``; none in the paper), there to show configurations where the
guarantees fail. What is left out, and why:

* the viscous friction ``Fv`` is linear and joins ``B``; the smooth Coulomb
  term ``Fc tanh(w / vs)`` is a second nonlinearity (of ``w``) and is
  *ignored* by the criteria (a result with it needs a multivariable
  criterion; it is passive, ``w T_f >= 0``). The results carry a note when
  ``Fc > 0``. The simulations here include it.
* the PI's feedforward ``f̂`` is zero at ``w_d = 0``; its robustifying
  ``v1 = robust_gain sgn(e)`` (0 by default) is another nonlinearity, also
  ignored with a note.

Sector of a piecewise-linear map
--------------------------------
The criteria need ``k1 <= P(σ)/σ <= k2`` for ``σ ≠ 0``. On each segment
``P(σ)/σ = m + c/σ`` is monotone, so the extremes are at the knots, at
``0±`` (the slopes next to zero) and at ``±∞`` (the outer slopes): that is
:func:`map_sector`. It can be narrower than the range of the slopes (a steep
stretch away from zero is diluted); for the paper's map both are ``[0.5, 2]``.

Criteria (all grid-free)
------------------------
With ``k1 > 0`` the loop transformation ``φ = k1 σ + ψ``, ``ψ ∈ [0, κ]``,
``κ = k2 - k1`` gives ``G_T = G / (1 + k1 G)``; if ``G_T`` is Hurwitz (the
linear loop with gain ``k1`` is stable):

* circle criterion (also for time-varying ``φ``): ``1/κ + Re G_T(jω) > 0``
  for every ``ω`` (Khalil, *Nonlinear Systems*, 3rd ed., Thm 7.1);
* Popov criterion (time-invariant ``φ``): some ``q >= 0`` with
  ``1/κ + Re[(1 + jωq) G_T(jω)] > 0`` for every ``ω`` (Khalil Thm 7.3;
  for ``κ = ∞``: ``(1 + q s) G_T`` strictly positive real).

``G`` has the PI's integrator, so ``k1 = 0`` (a dead zone, a saturation) is
the *critical case*: ``G`` itself is not Hurwitz and the circle criterion
does not apply (a time-varying gain that fades to 0 leaves the integrator
free). Popov's own theorem covers it (Popov 1961; see e.g. the statement in
Wikipedia's "Popov criterion"): with ``G(s) = ρ/s + G_0(s)``, ``G_0`` Hurwitz,
residue ``ρ > 0``, and ``φ`` in the *open* sector (``σ φ(σ) > 0`` for
``σ ≠ 0``, which gives ``∫φ = ∞`` both ways for these monotone maps), the
loop is globally asymptotically stable if some ``q > 0`` gives
``1/k2 + Re[(1 + jωq) G(jω)] > 0`` for all ``ω``. A saturation qualifies;
a dead zone does not: it is zero on an interval around 0, every PI state with
``Ki ξ`` in that interval is an equilibrium, and no criterion can prove the
origin globally asymptotically stable because it is not.

``Re[(1 + jωq) G_T(jω)] = (A(x) + q B(x)) / Q(x)`` with ``x = ω²`` and real
polynomials ``A, B, Q`` (:func:`popov_polynomials`), so every condition is
the positivity of a polynomial on ``x >= 0``, checked by its real roots —
no frequency grid. The infimum over ``ω`` comes from the stationary points
of the rational function (and ``x = 0``, ``x -> ∞``; a 400-point log grid
over ``[1e-4 ω_min, 1e4 ω_max]`` of the pole/zero magnitudes is evaluated as
well, as a safety net against an inaccurate root), the best ``q`` from a
1-D search: the infimum is concave in ``q``, so a log-spaced scan of 161
values over 8 decades around ``1/ω_c`` (``ω_c`` the geometric mean of the
pole/zero magnitudes), refined by a bounded scalar search, finds it. The
reported ``q`` is the smallest scanned value that proves the sector (``0``
when the circle's condition already holds), else the best one; a ``q``
whose multiplier zero ``-1/q`` would cancel a pole of ``G_T`` is skipped.
``guaranteed_upper`` is the supremum ``k*``: every sector ``[k1, k]`` with
``k < k*`` is proved. The criteria are sufficient conditions: a failed one
says nothing about instability (the tests show a loop that fails Popov and
settles, and one that fails it and diverges).

Limit cycles
------------
:func:`predict_limit_cycles` solves the harmonic balance
``1 + G(jω) N(A) = 0`` with the closed forms of :mod:`pwlcomp.descfcn`.
For an asymmetric map the integrator shifts the actuator input by the bias
that cancels the actuator's DC output (``zero_mean_bias``), so ``N`` is the
first-harmonic gain *at that bias*. A real ``N`` (static map) needs a phase
crossover of ``G``, found from a polynomial's roots, and ``N(A) = -1/G(jω)``
is solved on an amplitude grid by bracketing; a complex ``N`` (backlash)
needs the curves ``-1/N(A)`` and ``G(jω)`` (3000 log-spaced frequencies over
9 decades) to cross, each crossing refined by a 2-D root solve. Stability of
a predicted cycle is Loeb's criterion: a small increase of ``A`` must move
the root ``s(A)`` of ``1 + G(s) N(A) = 0`` into the left half-plane,
``Re ds/dA < 0``. The describing function ignores the harmonics, so the
predictions are approximations (the tests measure 1–4 % against
simulations with a lag in the loop).
"""

from __future__ import annotations

import math
import numbers

import control as ct
import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar, root

from . import _validate as _v
from .blocks import actuator as actuator_block
from .blocks import pi_controller, pi_output, plant_accel
from .blocks import plant as plant_block
from .descfcn import (
    _kernel,
    backlash_describing_function,
    biased_describing_function,
    zero_mean_bias,
)
from .nonlinearity import backlash_output, backlash_rate, pwl_map
from .params import PaperConfig, PIParams

__all__ = [
    "loop_transfer_function",
    "map_sector",
    "actuator_sector",
    "popov_polynomials",
    "circle_criterion",
    "popov_criterion",
    "absolute_stability",
    "phase_crossovers",
    "limit_cycles",
    "predict_limit_cycles",
    "lure_loop",
    "simulate_lure",
    "oscillation",
]

#: a root of a real polynomial counts as real when |Im| <= this times (1 + |Re|)
_REAL_ROOT_TOL = 1e-7
#: q scan: 161 log-spaced values over 1e-4 .. 1e4 times 1/ω_c
_Q_SCAN = np.logspace(-4.0, 4.0, 161)


# --------------------------------------------------------------------------
# the linear part
# --------------------------------------------------------------------------
def _config(config) -> PaperConfig:
    cfg = PaperConfig() if config is None else config
    if not isinstance(cfg, PaperConfig):
        raise TypeError(f"config must be a PaperConfig, got {cfg!r}")
    return cfg


def _lags(actuator_lag) -> tuple[float, ...]:
    """``actuator_lag`` (None, a time constant or a sequence of them) as a tuple."""
    if actuator_lag is None:
        return ()
    if isinstance(actuator_lag, numbers.Real) and not isinstance(actuator_lag, bool):
        return (_v.real("actuator_lag", actuator_lag, positive=True),)
    return _v.real_sequence("actuator_lag", actuator_lag, positive=True)


def loop_transfer_function(config: PaperConfig | None = None, *,
                           actuator_lag=None) -> ct.TransferFunction:
    """``G(s) = (Kp s + Ki) / (s (M s + B + Fv)) · Π 1/(τ_i s + 1)``.

    The linear part of the Lur'e loop ``σ = -G φ(σ)`` (module docstring):
    from the actuator output ``T`` to the PI output ``T_des`` with the sign
    flipped.

    Parameters
    ----------
    config : PaperConfig, optional
        Plant and PI gains (the paper's by default); the viscous friction
        ``Fv`` is added to ``B``, the Coulomb part ignored.
    actuator_lag : float or sequence of float, optional
        Time constants (s, ``> 0``) of first-order lags between actuator and
        plant; none by default.

    Returns
    -------
    control.TransferFunction
        Named ``G``, input ``T``, output ``T_des``.

    Raises
    ------
    TypeError
        For a config that is not a PaperConfig.
    ValueError
        For a non-positive or non-finite time constant, or ``Kp = Ki = 0``
        (no loop).

    Examples
    --------
    >>> G = loop_transfer_function()
    >>> G.num[0][0].tolist(), G.den[0][0].tolist()
    ([0.3, 1.1], [0.015, 0.951, 0.0])
    """
    cfg = _config(config)
    lags = _lags(actuator_lag)
    Kp, Ki = cfg.pi.Kp, cfg.pi.Ki
    if Kp == 0.0 and Ki == 0.0:
        raise ValueError("the PI gains are Kp = Ki = 0: there is no loop to analyse")
    fr = cfg.plant.friction
    B = cfg.plant.B + (fr.viscous if fr is not None else 0.0)
    if Ki > 0.0:
        num, den = [Kp, Ki], [cfg.plant.M, B, 0.0]
    else:
        num, den = [Kp], [cfg.plant.M, B]
    for tau in lags:
        den = np.polymul(den, [tau, 1.0])
    return ct.tf(num, den, inputs="T", outputs="T_des", name="G")


def _numden(G):
    """Numerator and denominator (highest power first) of a SISO transfer function."""
    if not isinstance(G, ct.TransferFunction):
        if isinstance(G, ct.StateSpace):
            G = ct.ss2tf(G)
        else:
            raise TypeError(f"G must be a SISO control.TransferFunction, got {G!r}")
    if G.ninputs != 1 or G.noutputs != 1 or not G.isctime():
        raise ValueError(f"G must be a continuous-time SISO system, got {G!r}")
    num = np.trim_zeros(np.asarray(G.num[0][0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(G.den[0][0], dtype=float), "f")
    if num.size == 0:
        raise ValueError("G is identically zero: there is no loop")
    if num.size > den.size:
        raise ValueError(f"G must be proper, got numerator degree {num.size - 1} > "
                         f"denominator degree {den.size - 1}")
    return num, den


# --------------------------------------------------------------------------
# sectors
# --------------------------------------------------------------------------
def map_sector(knots, values, slopes) -> tuple[float, float]:
    """The sector ``[k1, k2]`` of ``P(σ)/σ`` (``σ ≠ 0``) of a piecewise-linear map.

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays (:meth:`pwlcomp.PiecewiseLinear.kernel_arrays`);
        the map must satisfy ``P(0) = 0``.

    Returns
    -------
    (float, float)
        ``k1 = inf P(σ)/σ`` and ``k2 = sup P(σ)/σ``.

    Raises
    ------
    ValueError
        If ``P(0) != 0``, if ``P(σ)/σ`` is negative somewhere (no sector
        ``[k1, k2]`` with ``k1 >= 0``), or if the map is identically zero
        (``k2 = 0``: the loop is open, there is no sector to speak of).

    Examples
    --------
    >>> map_sector((-0.6, 0.0, 0.7), (-0.42, 0.0, 0.7), (0.5, 0.7, 1.0, 2.0))
    (0.5, 2.0)
    >>> map_sector((-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0, 0.0))   # saturation
    (0.0, 1.0)

    A steep stretch away from zero is diluted: the slopes span [1, 5], the
    sector only [1, P(0.6)/0.6]:

    >>> k1, k2 = map_sector((0.5, 0.6), (0.5, 1.0), (1.0, 5.0, 1.0))
    >>> k1, round(k2, 6)
    (1.0, 1.666667)
    """
    c, v, m = _kernel(knots, values, slopes)
    p0 = float(pwl_map(0.0, c, v, m)) if c.size else 0.0
    if abs(p0) > 1e-12 * (1.0 + float(np.max(np.abs(v))) if v.size else 1.0):
        raise ValueError(f"the map must satisfy P(0) = 0 to lie in a sector, got P(0) = {p0!r}")
    j0r = int(np.searchsorted(c, 0.0, side="right"))   # segment just right of 0
    j0l = int(np.searchsorted(c, 0.0, side="left"))    # segment just left of 0
    ratios = [m[0], m[-1], m[j0r], m[j0l]]
    ratios += [float(vk / ck) for vk, ck in zip(v, c, strict=True) if ck != 0.0]
    k1, k2 = float(min(ratios)), float(max(ratios))
    if k1 < 0.0:
        raise ValueError(
            f"P(σ)/σ takes the negative value {k1!r}: the map lies in no sector [k1, k2] "
            "with k1 >= 0"
        )
    if k2 == 0.0:
        raise ValueError("the map is identically zero: the loop is open, there is no sector")
    return k1, k2


def actuator_sector(actuator) -> dict:
    """Sector data of a pwlcomp actuator, or why it has none.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity
        A static map (``kernel_arrays()``) or a backlash.

    Returns
    -------
    dict
        ``static`` (bool); ``m_min``, ``m_max`` (the sector of
        :func:`map_sector`, ``None`` for a backlash); ``slope_min``,
        ``slope_max`` (the range of the segment slopes); ``open_sector``
        (``σ P(σ) > 0`` for every ``σ ≠ 0``); ``zero_interval`` (``[a, b]``,
        the stretch around 0 where ``P = 0``, or ``None``); ``note``.

    Raises
    ------
    TypeError
        For an object that is neither.

    Examples
    --------
    >>> from pwlcomp import Backlash, DeadZone
    >>> s = actuator_sector(DeadZone(-0.15, 0.2))
    >>> s["m_min"], s["m_max"], s["open_sector"], s["zero_interval"]
    (0.0, 1.0, False, [-0.15, 0.2])
    >>> actuator_sector(Backlash(0.1))["static"]
    False
    """
    if _is_play(actuator):
        return {
            "static": False, "m_min": None, "m_max": None,
            "slope_min": float(actuator.slope), "slope_max": float(actuator.slope),
            "open_sector": None, "zero_interval": None,
            "note": "a backlash is not a static map: its output depends on its memory, so "
                    "it lies in no sector and the circle and Popov criteria do not apply; "
                    "see predict_limit_cycles",
        }
    if not hasattr(actuator, "kernel_arrays"):
        raise TypeError(f"actuator must be a static map or a backlash, got {actuator!r}")
    c, v, m = actuator.kernel_arrays()
    k1, k2 = map_sector(c, v, m)
    right = m[int(np.searchsorted(c, 0.0, side="right"))]
    left = m[int(np.searchsorted(c, 0.0, side="left"))]
    zero = None
    if right == 0.0 or left == 0.0:
        edges = np.concatenate(([-math.inf], c, [math.inf]))
        jr = int(np.searchsorted(c, 0.0, side="right"))
        jl = int(np.searchsorted(c, 0.0, side="left"))
        a = float(edges[jl]) if left == 0.0 else 0.0
        b = float(edges[jr + 1]) if right == 0.0 else 0.0
        zero = [a, b]
    note = ""
    if k1 == 0.0:
        note = ("lower sector bound 0: the critical case of the PI integrator" +
                ("; the map is zero around 0, so the loop has a continuum of equilibria"
                 if zero else ""))
    return {
        "static": True, "m_min": k1, "m_max": k2,
        "slope_min": float(np.min(m)), "slope_max": float(np.max(m)),
        "open_sector": zero is None, "zero_interval": zero, "note": note,
    }


# --------------------------------------------------------------------------
# polynomial machinery
# --------------------------------------------------------------------------
def _split(p_high):
    """``p(jω) = E(ω²) + jω O(ω²)``: ``(E, O)`` as low-first coefficient arrays."""
    c = np.asarray(p_high, dtype=float)[::-1]          # low-first
    k = np.arange(c.size)
    sign = np.where((k // 2) % 2 == 0, 1.0, -1.0)      # j^k = (-1)^(k//2) (· j if odd)
    even = (c * sign)[0::2]
    odd = (c * sign)[1::2]
    return (even if even.size else np.zeros(1)), (odd if odd.size else np.zeros(1))


def _mirror(p_high):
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
        E0, O0 = _split(np.polymul(num, _mirror(d0)))
        Q, _ = _split(np.polymul(d0, _mirror(d0)))
        return O0, E0, Q
    E, Od = _split(np.polymul(num, _mirror(den)))
    Q, _ = _split(np.polymul(den, _mirror(den)))
    return E, -npoly.polymulx(Od), Q


def _real_nonneg_roots(p_low):
    p = np.trim_zeros(np.asarray(p_low, dtype=float), "b")
    if p.size <= 1:
        return np.zeros(0)
    r = np.roots(p[::-1])
    real = r[np.abs(r.imag) <= _REAL_ROOT_TOL * (1.0 + np.abs(r.real))].real
    return np.sort(real[real >= 0.0])


def _value_at_inf(P, Q):
    """``lim_{x→∞} P(x)/Q(x)`` (``±inf`` if P has the higher degree)."""
    P = np.trim_zeros(np.asarray(P, dtype=float), "b")
    Q = np.trim_zeros(np.asarray(Q, dtype=float), "b")
    if P.size == 0 or P.size < Q.size:
        return 0.0
    if P.size == Q.size:
        return float(P[-1] / Q[-1])
    return math.copysign(math.inf, P[-1] * Q[-1])


def _inf_rational(P, Q, x_grid):
    """``(inf, x_at)`` of ``P(x)/Q(x)`` over ``x ∈ [0, ∞]`` (``x_at = inf`` at the limit)."""
    dP = npoly.polyder(P) if P.size > 1 else np.zeros(1)
    dQ = npoly.polyder(Q) if Q.size > 1 else np.zeros(1)
    crit = _real_nonneg_roots(npoly.polysub(npoly.polymul(dP, Q), npoly.polymul(P, dQ)))
    xs = np.concatenate(([0.0], crit, x_grid))
    vals = npoly.polyval(xs, P) / npoly.polyval(xs, Q)
    i = int(np.argmin(vals))
    v_inf = _value_at_inf(P, Q)
    if v_inf < vals[i]:
        return v_inf, math.inf
    return float(vals[i]), float(xs[i])


def _positive_on_halfline(R) -> bool:
    """``R(x) > 0`` for every ``x >= 0`` (including ``x -> ∞``), by its real roots."""
    R = np.trim_zeros(np.asarray(R, dtype=float), "b")
    if R.size == 0 or R[0] <= 0.0 or R[-1] <= 0.0:
        return False
    return _real_nonneg_roots(R).size == 0


def _hurwitz(p_high) -> tuple[bool, np.ndarray]:
    r = np.roots(np.asarray(p_high, dtype=float))
    return bool(np.all(r.real < 0.0)), r


def _omega_scale(num, den) -> float:
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    return float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0


def _x_grid(num, den):
    """A log grid of x = ω² spanning 1e-4 ω_min .. 1e4 ω_max (a safety net only)."""
    mags = np.abs(np.concatenate((np.roots(num) if len(num) > 1 else [],
                                  np.roots(den) if len(den) > 1 else [])))
    mags = mags[mags > 0]
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(2 * math.log10(lo * 1e-4), 2 * math.log10(hi * 1e4), 400)


def _omega(x) -> float | None:
    return None if math.isinf(x) else float(math.sqrt(x))


def _inf_or_none(x):
    return None if x is None or math.isinf(x) else float(x)


def _transform(G, lower):
    """``(num, den_T, case, info)``: the loop-transformed linear part and its case."""
    num, den = _numden(G)
    if lower > 0.0:
        den_t = np.polyadd(den, lower * num)
        ok, poles = _hurwitz(den_t)
        if not ok:
            return num, den_t, "unstable", {
                "reason": f"the linear loop with the lower gain {lower:g} is unstable "
                          f"(closed-loop poles {np.round(poles, 6).tolist()}): "
                          "a linear map inside the sector destabilises the loop"}
        return num, den_t, "hurwitz", {}
    ok, poles = _hurwitz(den)
    if ok:
        return num, den, "hurwitz", {}
    if den[-1] == 0.0:
        ok0, poles0 = _hurwitz(den[:-1])
        if ok0 and den[:-1][-1] != 0.0:
            rho = float(num[-1] / den[:-1][-1])
            return num, den, "critical", {"residue": rho}
    return num, den, "unsupported", {
        "reason": f"G has poles {np.round(poles, 6).tolist()}: with lower sector bound 0 "
                  "only a Hurwitz G or one simple pole at 0 is covered"}


def _best_q(A, B, Q, xg, q_scale, *, allow_zero=True):
    """``(q*, m(q*), x_at, scan_q, scan_m)``: ``q*`` maximises ``m(q) = inf_x (A + qB)/Q``.

    A log scan of :data:`_Q_SCAN` times ``1/q_scale`` (after ``q = 0`` if
    allowed), then a bounded refinement next to the best scan value (``m``
    is concave in ``q``, so it is unimodal).
    """
    def m(q):
        return _inf_rational(npoly.polyadd(A, q * B), Q, xg)

    qs = np.concatenate(([0.0] if allow_zero else [], _Q_SCAN / q_scale))
    vals = np.array([m(q)[0] for q in qs])
    i = int(np.argmax(vals))
    q_best, (v_best, x_best) = float(qs[i]), m(float(qs[i]))
    lo, hi = qs[max(i - 1, 0)], qs[min(i + 1, qs.size - 1)]
    if hi > lo:
        res = minimize_scalar(lambda q: -m(q)[0], bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10 * hi})
        if -res.fun > v_best:
            q_best = float(res.x)
            v_best, x_best = m(q_best)
    return q_best, v_best, x_best, qs, vals


def _criterion(G, lower, upper, *, popov, open_lower=True):
    lower = _v.real("lower", lower, nonnegative=True)
    upper = _v.real("upper", upper, finite=False)
    if not upper > lower:
        raise ValueError(f"upper must be > lower = {lower!r}, got {upper!r}")
    num, den_t, case, info = _transform(G, lower)
    kappa = upper - lower
    out = {"holds": False, "lower": lower, "upper": _inf_or_none(upper), "case": case,
           "q": None, "margin": None, "frequency": None, "guaranteed_upper": None}
    if case in ("unstable", "unsupported"):
        out["holds"] = False if case == "unstable" else None
        out.update(info)
        return out
    if case == "critical":
        if not popov:
            out["holds"] = None
            out["reason"] = ("the circle criterion does not apply with lower sector bound 0 "
                             "and an integrator in G (the critical case)")
            return out
        out["residue"] = info["residue"]
        if info["residue"] <= 0.0:
            out["reason"] = f"the residue of G at s = 0 is {info['residue']!r} <= 0"
            return out
        if not open_lower:
            out["reason"] = ("the map is zero on an interval around 0: every PI state in it "
                             "is an equilibrium, the origin is not globally asymptotically "
                             "stable")
            return out
    A, B, Q = popov_polynomials(num, den_t)
    xg = _x_grid(num, den_t)
    real_poles = [p.real for p in np.roots(den_t) if abs(p.imag) <= 1e-12 and p.real < 0]

    def sector_holds(q):
        if q > 0 and any(abs(1.0 + q * p) < 1e-9 for p in real_poles):
            return False  # the multiplier's zero -1/q would cancel a pole of G_T
        P = npoly.polyadd(A, q * B)
        if math.isinf(kappa):
            if case == "critical":  # Popov's critical case: inf_ω Re[...] > 0
                return _positive_on_halfline(P) and _value_at_inf(P, Q) > 0.0
            # (1 + q s) G_T strictly positive real (Khalil, Lemma 6.1)
            return _positive_on_halfline(P) and (
                _value_at_inf(P, Q) > 0.0
                or np.trim_zeros(Q, "b").size - np.trim_zeros(P, "b").size == 1)
        return _positive_on_halfline(npoly.polyadd(kappa * P, Q))

    if popov:
        q_best, m_best, x_best, qs, vals = _best_q(
            A, B, Q, xg, _omega_scale(num, den_t), allow_zero=case == "hurwitz")
        # report the smallest scanned q that proves the sector (q = 0: the
        # circle's own multiplier), else the best one and where it fails
        q = next((float(qq) for qq, vv in zip(qs, vals, strict=True)
                  if vv + (0.0 if math.isinf(kappa) else 1.0 / kappa) > 0.0
                  and sector_holds(qq)), q_best)
    else:
        q = 0.0
        m_best, x_best = _inf_rational(A, Q, xg)
    m_q, x_q = _inf_rational(npoly.polyadd(A, q * B), Q, xg)
    out.update({
        "holds": bool(sector_holds(q)), "q": float(q),
        "margin": float(m_q) + (0.0 if math.isinf(kappa) else 1.0 / kappa),
        "frequency": _omega(x_q),
        "guaranteed_upper": None if m_best >= 0.0 else lower + 1.0 / (-m_best),
    })
    return out


def circle_criterion(G, lower: float, upper: float) -> dict:
    """The circle criterion for ``σ = -G φ(t, σ)``, ``φ`` in the sector ``[lower, upper]``.

    Parameters
    ----------
    G : control.TransferFunction
        The SISO linear part (e.g. :func:`loop_transfer_function`).
    lower, upper : float
        The sector, ``0 <= lower < upper`` (``upper = inf`` allowed).

    Returns
    -------
    dict
        ``holds`` (bool; ``None`` where the criterion does not apply: lower
        bound 0 with an integrator in ``G``); ``case`` (``"hurwitz"``,
        ``"critical"``, ``"unstable"``, ``"unsupported"``); ``margin``
        (``1/κ + min_ω Re G_T``, positive when it holds); ``frequency``
        (rad/s, where that minimum is; ``None`` at ``ω -> ∞``);
        ``guaranteed_upper`` (the largest upper bound for which it holds,
        ``None`` for unbounded); ``reason`` when it cannot hold.

    Raises
    ------
    TypeError, ValueError
        For a bad ``G`` or sector.

    Examples
    --------
    ``G = 1/(s+1)^3``: ``Re G(jω) = (1 - 3ω²)/(1 + ω²)³`` is smallest,
    ``-1/4``, at ``ω = 1``, so the circle criterion guarantees ``[0, 4)``:

    >>> import control as ct
    >>> r = circle_criterion(ct.tf([1], [1, 3, 3, 1]), 0.0, 3.9)
    >>> r["holds"], round(r["guaranteed_upper"], 9), round(r["frequency"], 9)
    (True, 4.0, 1.0)
    """
    return _criterion(G, lower, upper, popov=False)


def popov_criterion(G, lower: float, upper: float, *, open_lower: bool = True) -> dict:
    """The Popov criterion for ``σ = -G φ(σ)``, static ``φ`` in ``[lower, upper]``.

    Parameters
    ----------
    G : control.TransferFunction
        The SISO linear part.
    lower, upper : float
        The sector, ``0 <= lower < upper`` (``upper = inf`` allowed).
    open_lower : bool
        In the critical case (``lower = 0``, an integrator in ``G``): whether
        ``σ φ(σ) > 0`` for every ``σ ≠ 0`` (true for a saturation, false for a
        dead zone).

    Returns
    -------
    dict
        As :func:`circle_criterion`, plus ``q`` (the multiplier ``1 + q s``
        found, the best over ``q >= 0``; ``q > 0`` in the critical case) and,
        in the critical case, ``residue`` (``lim s G(s)``).

    Raises
    ------
    TypeError, ValueError
        For a bad ``G`` or sector.

    Examples
    --------
    The same ``G = 1/(s+1)^3``: its linear loop is stable up to gain 8, and
    with ``q = 1``, ``Re[(1 + jω) G(jω)] = (1 - ω²)/(1 + ω²)²`` has its
    minimum ``-1/8`` at ``ω = √3``: Popov proves all of ``[0, 8)``:

    >>> import control as ct
    >>> r = popov_criterion(ct.tf([1], [1, 3, 3, 1]), 0.0, 7.9)
    >>> r["holds"], round(r["guaranteed_upper"], 9)
    (True, 8.0)
    """
    _v.boolean("open_lower", open_lower)
    return _criterion(G, lower, upper, popov=True, open_lower=open_lower)


def _notes(cfg) -> list[str]:
    notes = []
    fr = cfg.plant.friction
    if fr is not None and fr.coulomb > 0.0:
        notes.append("Coulomb friction is ignored by the criteria (a second, passive "
                     "nonlinearity); its viscous part is included")
    if cfg.pi.robust_gain > 0.0:
        notes.append("the PI's robustifying term robust_gain*sgn(e) is ignored by the "
                     "criteria")
    return notes


def absolute_stability(config: PaperConfig | None = None, *, actuator_lag=None) -> dict:
    """Circle and Popov verdicts for the PI-only loop ``T = P(T_des)``.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (the paper's by default).
    actuator_lag : float or sequence of float, optional
        Time constants of first-order lags between actuator and plant.

    Returns
    -------
    dict (JSON-ready: floats, ``None`` for unbounded, booleans)
        ``G``: ``{"num", "den"}``; ``sector``: :func:`actuator_sector`;
        ``circle``, ``popov``: :func:`circle_criterion`,
        :func:`popov_criterion` on the actuator's sector;
        ``guaranteed_sector``: ``{"lower", "upper", "lower_open"}``, the
        largest sector with the actuator's lower bound for which Popov proves
        stability (``upper`` ``None``: unbounded); ``popov_from_zero``: the
        critical-case Popov result on ``(0, m_max]`` when ``G`` has an
        integrator (it shows how far below the actuator's lower bound the
        guarantee extends), else ``None``; ``notes``.

    Raises
    ------
    TypeError, ValueError
        For a bad config or lag.

    Examples
    --------
    The paper's loop: ``Re G(jω) > 0`` at every frequency, so every sector
    is fine.

    >>> r = absolute_stability()
    >>> r["sector"]["m_min"], r["sector"]["m_max"], r["circle"]["holds"], r["popov"]["holds"]
    (0.5, 2.0, True, True)
    >>> r["guaranteed_sector"]
    {'lower': 0.5, 'upper': None, 'lower_open': False}
    """
    cfg = _config(config)
    G = loop_transfer_function(cfg, actuator_lag=actuator_lag)
    sec = actuator_sector(cfg.actuator)
    out = {
        "G": {"num": [float(c) for c in G.num[0][0]], "den": [float(c) for c in G.den[0][0]]},
        "actuator_lag": list(_lags(actuator_lag)),
        "sector": sec, "notes": _notes(cfg),
    }
    if not sec["static"]:
        na = {"holds": None, "reason": sec["note"]}
        out.update(circle=na, popov=dict(na), guaranteed_sector=None, popov_from_zero=None)
        return out
    k1, k2 = sec["m_min"], sec["m_max"]
    out["circle"] = circle_criterion(G, k1, k2)
    out["popov"] = popov_criterion(G, k1, k2, open_lower=sec["open_sector"])
    p = out["popov"]
    out["guaranteed_sector"] = None if "reason" in p else {
        "lower": k1, "upper": p["guaranteed_upper"], "lower_open": p["case"] == "critical"}
    _, den = _numden(G)
    out["popov_from_zero"] = (popov_criterion(G, 0.0, k2, open_lower=True)
                              if den[-1] == 0.0 else None)
    return out


# --------------------------------------------------------------------------
# limit cycles
# --------------------------------------------------------------------------
def phase_crossovers(G) -> list[float]:
    """Frequencies ``ω > 0`` where ``G(jω)`` is real and negative (phase -180°).

    Roots of ``Im[num(jω) den(-jω)] = 0``: a polynomial, no grid.

    Parameters
    ----------
    G : control.TransferFunction
        SISO.

    Returns
    -------
    list of float
        rad/s, increasing; empty when the phase never reaches -180°.

    Raises
    ------
    TypeError, ValueError
        For a ``G`` that is not a proper continuous-time SISO system.

    Examples
    --------
    >>> import control as ct
    >>> [round(w, 6) for w in phase_crossovers(ct.tf([1], [1, 3, 3, 1]))]
    [1.732051]
    >>> phase_crossovers(loop_transfer_function())
    []
    """
    num, den = _numden(G)
    _, odd = _split(np.polymul(num, _mirror(den)))
    out = []
    for x in _real_nonneg_roots(odd):
        if x <= 0.0:
            continue
        w = math.sqrt(x)
        g = complex(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
        if g.real < 0.0:
            out.append(w)
    return out


def _is_play(nl) -> bool:
    return hasattr(nl, "kernel_params") and hasattr(nl, "width")


def _eff_df(actuator, dc_gain):
    """``A -> (N(A), bias(A))``: the first-harmonic gain at the balancing bias."""
    if _is_play(actuator):
        hw, slope, _ = actuator.kernel_params()

        def n_play(A):  # the play is shift-equivariant: no bias is needed
            return complex(backlash_describing_function(hw, slope, A)), 0.0
        return n_play
    kv = actuator.kernel_arrays()

    def n_static(A):
        b = zero_mean_bias(*kv, A, dc_gain=dc_gain)
        return complex(biased_describing_function(*kv, A, b)[1]), float(b)
    return n_static


def _loeb(num, den, s0, A0, N):
    """``Re ds/dA`` of the root ``s(A)`` of ``1 + G(s) N(A) = 0`` at ``(s0, A0)``."""
    d0 = np.polyval(den, s0)
    g = np.polyval(num, s0) / d0
    dg = (np.polyval(np.polyder(num), s0) * d0
          - np.polyval(num, s0) * np.polyval(np.polyder(den), s0)) / d0 ** 2
    h = 1e-6 * A0
    dN = (N(A0 + h)[0] - N(A0 - h)[0]) / (2 * h)
    return float((-(g * dN) / (dg * N(A0)[0])).real)


def _amplitude_grid(actuator, amplitudes):
    if amplitudes is not None:
        a = np.asarray(_v.real_sequence("amplitudes", amplitudes, positive=True), dtype=float)
        if a.size < 2:
            raise ValueError(f"amplitudes must have at least 2 elements, got {a.size}")
        return np.sort(a)
    if _is_play(actuator):
        return actuator.width / 2 * (1.0 + np.logspace(-6, 4, 600))
    c = actuator.kernel_arrays()[0]
    scale = float(np.max(np.abs(c))) if c.size and np.max(np.abs(c)) > 0 else 1.0
    return scale * np.logspace(-3, 4, 600)


def _static_balance(num, den, G, N, amps):
    """Real ``N``: a cycle sits at a phase crossover ``ω`` with ``N(A) = -1/Re G(jω)``."""
    found = []
    for w in phase_crossovers(G):
        g = complex(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
        target = -1.0 / g.real

        def gap(a, target=target):
            return N(a)[0].real - target

        vals = np.array([gap(a) for a in amps])
        for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
            found.append((brentq(gap, amps[i], amps[i + 1], xtol=1e-13 * amps[i],
                                 rtol=1e-13), w))
    return found


def _complex_balance(num, den, N, amps):
    """Complex ``N``: intersect the curves ``-1/N(A)`` and ``G(jω)``, refine in 2-D."""
    wc = _omega_scale(num, den)
    ws = wc * np.logspace(-5.0, 4.0, 3000)
    gs = np.polyval(num, 1j * ws) / np.polyval(den, 1j * ws)
    ns = np.array([N(a)[0] for a in amps])
    ok = ns != 0
    crit = np.where(ok, -1.0 / np.where(ok, ns, 1.0), np.nan)

    def resid(z):
        a, w = math.exp(z[0]), math.exp(z[1])
        r = 1.0 + np.polyval(num, 1j * w) / np.polyval(den, 1j * w) * N(a)[0]
        return [r.real, r.imag]

    found = []
    for i in np.flatnonzero(ok[:-1] & ok[1:]):
        for j in _segment_hits(crit[i], crit[i + 1], gs):
            # judged by the residual: hybr reports "no progress" once it sits at
            # machine precision
            sol = root(resid, [math.log(amps[i]), math.log(ws[j])], tol=1e-14)
            if np.max(np.abs(resid(sol.x))) < 1e-9:
                found.append((math.exp(sol.x[0]), math.exp(sol.x[1])))
    return found


def limit_cycles(G, actuator, *, amplitudes=None) -> list[dict]:
    """Harmonic balance ``1 + G(jω) N(A) = 0`` of a Lur'e loop ``σ = -G φ(σ)``.

    Parameters
    ----------
    G : control.TransferFunction
        The SISO linear part (e.g. :func:`loop_transfer_function`).
    actuator : pwlcomp.Nonlinearity
        A static map or a backlash; its closed-form describing function is
        used. For a static map ``N`` is taken at the bias that balances the
        loop at DC (:func:`pwlcomp.descfcn.zero_mean_bias`, with ``G(0)``;
        an integrator in ``G`` makes it the bias of zero mean output).
    amplitudes : sequence of float, optional
        The amplitude grid searched (then refined); by default 600
        log-spaced values over 7 decades from 1e-3 times the largest ``|knot|``
        (over 10 decades just above the half width for a backlash).

    Returns
    -------
    list of dict
        As :func:`predict_limit_cycles`.

    Raises
    ------
    TypeError, ValueError
        For a bad ``G``, actuator or grid.

    Examples
    --------
    python-control's example loop with a unit saturation:

    >>> import control as ct
    >>> from pwlcomp import Saturation
    >>> [(round(d["amplitude"], 4), round(d["frequency"], 4), d["stable"])
    ...  for d in limit_cycles(ct.tf([8], [1, 2, 2, 1]), Saturation(-1.0, 1.0))]
    [(3.344, 1.4142, True)]
    """
    num, den = _numden(G)
    if not (_is_play(actuator) or hasattr(actuator, "kernel_arrays")):
        raise TypeError(f"actuator must be a static map or a backlash, got {actuator!r}")
    dc_gain = math.inf if den[-1] == 0.0 else float(num[-1] / den[-1])
    N = _eff_df(actuator, dc_gain)
    amps = _amplitude_grid(actuator, amplitudes)
    found = (_complex_balance(num, den, N, amps) if _is_play(actuator)
             else _static_balance(num, den, G, N, amps))
    out = []
    for a0, w0 in sorted(found):
        if any(abs(a0 - d["amplitude"]) <= 1e-6 * a0 and abs(w0 - d["frequency"]) <= 1e-6 * w0
               for d in out):
            continue
        n0, bias = N(a0)
        g0 = complex(np.polyval(num, 1j * w0) / np.polyval(den, 1j * w0))
        loeb = _loeb(num, den, 1j * w0, a0, N)
        out.append({
            "amplitude": float(a0), "bias": float(bias), "frequency": float(w0),
            "period": float(2 * math.pi / w0), "N": [n0.real, n0.imag],
            "G": [g0.real, g0.imag], "stable": bool(loeb < 0.0), "loeb": loeb,
        })
    return out


def predict_limit_cycles(config: PaperConfig | None = None, *, actuator_lag=None,
                         amplitudes=None) -> list[dict]:
    """Describing-function limit cycles of the PI-only loop ``T = P(T_des)``.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration; any actuator (static map or backlash).
    actuator_lag : float or sequence of float, optional
        Lags between actuator and plant (see :func:`loop_transfer_function`).
    amplitudes : sequence of float, optional
        See :func:`limit_cycles`.

    Returns
    -------
    list of dict
        One per predicted cycle, by amplitude: ``amplitude`` (of ``σ =
        T_des``, the actuator's input), ``bias`` (its mean, nonzero for an
        asymmetric map), ``frequency`` (rad/s), ``period`` (s), ``N`` and
        ``G`` as ``[re, im]``, ``stable`` (Loeb's criterion) and ``loeb``
        (``Re ds/dA``). Empty when none is predicted: for a static map ``N``
        is real and positive, so a cycle needs ``G(jω)`` on the negative real
        axis, i.e. a phase crossover (:func:`phase_crossovers`).

    Raises
    ------
    TypeError, ValueError
        For a bad config, lag or amplitude grid.

    Examples
    --------
    The paper's loop keeps its phase in (-90°, 0°): no cycle, with any map.

    >>> predict_limit_cycles()
    []
    """
    cfg = _config(config)
    G = loop_transfer_function(cfg, actuator_lag=actuator_lag)
    return limit_cycles(G, cfg.actuator, amplitudes=amplitudes)


def _segment_hits(c0, c1, gs):
    """Indices j where the segment c0-c1 crosses the polyline segment gs[j]-gs[j+1]."""
    a, b = gs[:-1], gs[1:]
    t1 = c1 - c0
    t2 = b - a
    det = t1.imag * t2.real - t1.real * t2.imag
    d = c0 - a
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = (t2.imag * d.real - t2.real * d.imag) / det
        s2 = (t1.imag * d.real - t1.real * d.imag) / det
    hit = (np.abs(det) > 0) & (s1 >= 0) & (s1 <= 1) & (s2 >= 0) & (s2 <= 1)
    return np.flatnonzero(hit)


# --------------------------------------------------------------------------
# simulation of the same loop
# --------------------------------------------------------------------------
def lure_loop(config: PaperConfig | None = None, *,
              actuator_lag=None) -> ct.InterconnectedSystem:
    """The PI-only loop (with its optional lags) built from pwlcomp's blocks.

    ::

        w_d ─▶(+)─ e ─▶[pi]─ T_des ─▶[actuator]─ T ─▶[lag]─ T_lag ─▶[plant]─┬─▶ w
               ▲-                                                          │
               └───────────────────────────────────────────────────────────┘

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (its PI feedforward is dropped: it is zero at
        ``w_d = 0`` and the analysis leaves it out).
    actuator_lag : float or sequence of float, optional
        Lag time constants; without them ``T`` drives the plant directly.

    Returns
    -------
    control.InterconnectedSystem
        Input ``w_d``; outputs ``w, T_des, T``; states named by block
        (``pi_xi``, ``actuator_m`` for a backlash, ``lag_x[i]``,
        ``plant_w``).

    Raises
    ------
    TypeError, ValueError
        For a bad config or lag.

    Examples
    --------
    >>> sys = lure_loop(actuator_lag=0.5)
    >>> sys.state_labels
    ['pi_xi', 'lag_x[0]', 'plant_w']
    """
    cfg = _config(config)
    lags = _lags(actuator_lag)
    pi = pi_controller(PIParams(Kp=cfg.pi.Kp, Ki=cfg.pi.Ki, robust_gain=cfg.pi.robust_gain,
                                delta=cfg.pi.delta), name="pi")
    act = actuator_block(cfg.actuator, input="T_des", name="actuator")
    pl = plant_block(cfg.plant, name="plant")
    err = ct.summing_junction(inputs=["w_d", "-w"], output="e", name="error")
    blocks = [err, pi, act]
    if lags:
        # x[i]' = (x[i-1] - x[i]) / tau_i with x[-1] = T: x[i] is the i-th lag's output
        n = len(lags)
        a = np.diag([-1.0 / tau for tau in lags]) + np.diag(
            [1.0 / tau for tau in lags[1:]], -1)
        b = np.zeros((n, 1))
        b[0, 0] = 1.0 / lags[0]
        c = np.zeros((1, n))
        c[0, -1] = 1.0
        lag = ct.ss(a, b, c, 0.0, inputs="T", outputs="T_lag", name="lag",
                    states=[f"x[{i}]" for i in range(n)])
        pl = ct.nlsys(pl.updfcn, pl.outfcn, inputs=["T_lag", "T_d"], outputs=["w"],
                      states=["w"], name="plant")
        blocks += [lag, pl]
    else:
        blocks.append(pl)
    return ct.interconnect(blocks, inputs=["w_d"], outputs=["w", "T_des", "T"],
                           ignore_inputs=["T_d"], name="lure_loop")


def simulate_lure(config: PaperConfig | None = None, *, actuator_lag=None,
                  t_final: float = 100.0, xi0: float = 0.0, w0: float = 0.0,
                  n_points: int = 20001, rtol: float = 1e-8, atol: float = 1e-10,
                  blow_up: float = 1e6) -> ct.TimeResponseData:
    """Simulate the PI-only loop at ``w_d = 0`` from an initial state.

    The right-hand side is written with pwlcomp's kernels (``pi_output``,
    ``pwl_map`` / ``backlash_output``, ``plant_accel``), the same equations
    as :func:`lure_loop`, integrated by ``scipy.integrate.solve_ivp``
    (LSODA: the backlash's memory relaxes with its time constant of 1 ms,
    which is stiff next to cycles of seconds). A backlash is therefore pwlcomp's
    model, not the exact play: its reversals are late by at most
    ``time_constant``.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (its friction and ``robust_gain`` are included).
    actuator_lag : float or sequence of float, optional
        Lags between actuator and plant.
    t_final : float
        Horizon in s, ``> 0``.
    xi0, w0 : float
        Initial PI integral and velocity (``T_des(0) = Ki xi0 - Kp w0``).
    n_points : int
        Output samples, ``>= 2``.
    rtol, atol : float
        Solver tolerances.
    blow_up : float
        The run stops early (``diverged`` True) when ``|T_des|`` exceeds it.

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, T_des, T``; states as :func:`lure_loop`; attributes
        ``diverged`` (bool) and ``t_stop``.

    Raises
    ------
    TypeError, ValueError
        For bad arguments.

    Examples
    --------
    >>> r = simulate_lure(t_final=5.0, w0=1.0, n_points=51)
    >>> abs(float(r.outputs[0][-1])) < 0.05     # w decays
    True
    """
    cfg = _config(config)
    lags = _lags(actuator_lag)
    t_final = _v.real("t_final", t_final, positive=True)
    xi0 = _v.real("xi0", xi0)
    w0 = _v.real("w0", w0)
    n_points = _v.integer("n_points", n_points, minimum=2)
    blow_up = _v.real("blow_up", blow_up, positive=True)
    Kp, Ki, rg, dl = cfg.pi.Kp, cfg.pi.Ki, cfg.pi.robust_gain, cfg.pi.delta
    M, B = cfg.plant.M, cfg.plant.B
    fr = cfg.plant.friction
    fc, fv, vs = (0.0, 0.0, 1.0) if fr is None else (fr.coulomb, fr.viscous,
                                                       fr.velocity_scale)
    act = cfg.actuator
    play = _is_play(act)
    nlag = len(lags)
    taus = np.asarray(lags, dtype=float)
    if play:
        hw, slope, tau_m = act.kernel_params()
    else:
        kn, kv, ks = act.kernel_arrays()
    # states in lure_loop's order: [pi_xi, (actuator_m), lag_x..., plant_w]
    im = 1
    il = 1 + int(play)
    iw = il + nlag

    def outputs(x):
        e = -x[iw]
        T_des = pi_output(x[0], e, Kp, Ki, rg, dl)
        T = backlash_output(x[im], T_des, hw, slope) if play else pwl_map(T_des, kn, kv, ks)
        return e, T_des, T

    def rhs(t, x):
        e, T_des, T = outputs(x)
        dx = np.empty_like(x)
        dx[0] = e
        if play:
            dx[im] = backlash_rate(x[im], T_des, hw, slope, tau_m)
        src = T
        for i in range(nlag):
            dx[il + i] = (src - x[il + i]) / taus[i]
            src = x[il + i]
        dx[iw] = plant_accel(x[iw], src, 0.0, M, B, fc, fv, vs)
        return dx

    def escape(t, x):
        return blow_up - abs(outputs(x)[1])
    escape.terminal = True

    x0 = np.zeros(iw + 1)
    x0[0], x0[iw] = xi0, w0
    if play:
        x0[im] = act.initial_output
    t_eval = np.linspace(0.0, t_final, n_points)
    sol = solve_ivp(rhs, (0.0, t_final), x0, method="LSODA", t_eval=t_eval, rtol=rtol,
                    atol=atol, events=escape)
    if sol.status < 0:
        raise RuntimeError(f"simulate_lure: the solver failed: {sol.message}")
    y = np.array([outputs(sol.y[:, k]) for k in range(sol.t.size)]).T.reshape(3, -1)
    states = ["pi_xi"] + (["actuator_m"] if play else []) + [
        f"lag_x[{i}]" for i in range(nlag)] + ["plant_w"]
    resp = ct.TimeResponseData(
        sol.t, np.vstack([sol.y[iw], y[1], y[2]]), sol.y, np.zeros((1, sol.t.size)),
        issiso=False, output_labels=["w", "T_des", "T"], state_labels=states,
        input_labels=["w_d"], title="PI-only loop at w_d = 0", sysname="lure_loop",
        success=sol.success, message=sol.message)
    resp.diverged = bool(sol.status == 1)
    resp.t_stop = float(sol.t[-1]) if sol.t.size else 0.0
    return resp


def oscillation(t, y, *, settle: float = 0.5) -> dict:
    """Amplitude, bias and frequency of a steady oscillation in a sampled signal.

    Uses the samples after the fraction ``settle`` of the record: the bias
    is the mid-range, the amplitude half the range, the frequency
    ``2π / period`` from the mean spacing of the upward crossings of the
    bias (linearly interpolated).

    Parameters
    ----------
    t, y : array_like
        Time (increasing) and signal, the same length.
    settle : float
        Fraction ``0 <= settle < 1`` of the record discarded as transient.

    Returns
    -------
    dict
        ``amplitude``, ``bias``, ``frequency`` (rad/s; ``None`` with fewer
        than two crossings), ``cycles`` (crossings used minus one),
        ``drift`` (relative change of the amplitude between the two halves
        of the used part: near 0 for a settled cycle).

    Raises
    ------
    ValueError
        For mismatched lengths or a bad ``settle``.

    Examples
    --------
    >>> t = np.linspace(0, 20, 20001)
    >>> d = oscillation(t, 0.3 + 2 * np.sin(3 * t))
    >>> round(d["amplitude"], 3), round(d["bias"], 3), round(d["frequency"], 4)
    (2.0, 0.3, 3.0)
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).ravel()
    if t.shape != y.shape:
        raise ValueError(f"t and y must have the same length, got {t.size} and {y.size}")
    settle = _v.real("settle", settle, nonnegative=True)
    if not settle < 1.0:
        raise ValueError(f"settle must be < 1, got {settle!r}")
    keep = t >= t[0] + settle * (t[-1] - t[0])
    t, y = t[keep], y[keep]
    hi, lo = float(np.max(y)), float(np.min(y))
    bias, amp = 0.5 * (hi + lo), 0.5 * (hi - lo)
    z = y - bias
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
    freq = None if tc.size < 2 else float(2 * math.pi / np.mean(np.diff(tc)))
    half = y.size // 2
    a1 = 0.5 * (np.max(y[:half]) - np.min(y[:half]))
    a2 = 0.5 * (np.max(y[half:]) - np.min(y[half:]))
    return {"amplitude": amp, "bias": bias, "frequency": freq,
            "cycles": int(max(tc.size - 1, 0)),
            "drift": float((a2 - a1) / a1) if a1 > 0 else None}


