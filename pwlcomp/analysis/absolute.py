"""Absolute stability of the PI-only loop: the circle and Popov criteria.

The loop ``σ = -G(s) φ(σ)`` is :mod:`pwlcomp.analysis.lure`'s Lur'e system; the
actuator's sector ``[k1, k2]`` of ``φ(σ)/σ`` is :meth:`pwlcomp.Nonlinearity.sector`
(:func:`pwlcomp.nonlinearity.sectors.map_sector`). An actuator with memory (backlash) lies
in no sector, and neither does a map that is zero everywhere: for those
:func:`absolute_stability` answers ``holds: None`` with the reason (the
documented answer), and :mod:`pwlcomp.analysis.cycles` is the tool to use.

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
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.optimize import minimize_scalar

from .. import _validate as _v
from ..nonlinearity import check_actuator
from ..nonlinearity.sectors import zero_interval
from ..params.paper import PaperConfig, as_config
from ._freqpoly import (
    hurwitz,
    inf_rational,
    omega_scale,
    popov_polynomials,
    positive_on_halfline,
    safety_grid,
    value_at_inf,
)
from .lure import actuator_lags, loop_transfer_function, numden

__all__ = ["actuator_sector", "circle_criterion", "popov_criterion", "absolute_stability"]

#: q scan: 161 log-spaced values over 1e-4 .. 1e4 times 1/ω_c
_Q_SCAN = np.logspace(-4.0, 4.0, 161)


def actuator_sector(actuator) -> dict:
    """Sector data of a pwlcomp actuator, or why it has none.

    Asks the actuator: ``_isstatic()``, :meth:`~pwlcomp.Nonlinearity.sector`,
    ``segment_slopes()`` and its kernel's knots and slopes.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity
        Any actuator.

    Returns
    -------
    dict
        ``static`` (bool); ``m_min``, ``m_max`` (the sector, ``None`` when
        there is none: an actuator with memory, or a map without a sector);
        ``slope_min``, ``slope_max`` (the range of the segment slopes);
        ``open_sector`` (``σ P(σ) > 0`` for every ``σ ≠ 0``; ``None``
        without a sector); ``zero_interval`` (``[a, b]``, the stretch around
        0 where ``P = 0``, or ``None``); ``note``.

    Raises
    ------
    TypeError
        For an object that is not a pwlcomp actuator.

    Examples
    --------
    >>> from pwlcomp import Backlash, DeadZone
    >>> s = actuator_sector(DeadZone(-0.15, 0.2))
    >>> s["m_min"], s["m_max"], s["open_sector"], s["zero_interval"]
    (0.0, 1.0, False, [-0.15, 0.2])
    >>> actuator_sector(Backlash(0.1))["static"]
    False
    """
    act = check_actuator("actuator", actuator)
    slopes = act.segment_slopes()
    out: dict[str, Any] = {"static": act._isstatic(), "m_min": None, "m_max": None,
           "slope_min": float(min(slopes)), "slope_max": float(max(slopes)),
           "open_sector": None, "zero_interval": None}
    if not act._isstatic():
        out["note"] = (f"{type(act).__name__} has memory (its output depends on its state), "
                       "so it lies in no sector and the circle and Popov criteria do not "
                       "apply; see predict_limit_cycles")
        return out
    try:
        k1, k2 = act.sector()
    except ValueError as exc:
        out["note"] = f"no sector, the criteria do not apply: {exc}"
        return out
    k = act.kernel()
    zero = zero_interval(k.knots, k.slopes)
    note = ""
    if k1 == 0.0:
        note = ("lower sector bound 0: the critical case of the PI integrator" +
                ("; the map is zero around 0, so the loop has a continuum of equilibria"
                 if zero else ""))
    out.update(m_min=k1, m_max=k2, open_sector=zero is None, zero_interval=zero, note=note)
    return out


def _omega(x) -> float | None:
    return None if math.isinf(x) else float(math.sqrt(x))


def _inf_or_none(x):
    return None if x is None or math.isinf(x) else float(x)


def _transform(G, lower):
    """``(num, den_T, case, info)``: the loop-transformed linear part and its case."""
    num, den = numden(G)
    if lower > 0.0:
        den_t = np.polyadd(den, lower * num)
        ok, poles = hurwitz(den_t)
        if not ok:
            return num, den_t, "unstable", {
                "reason": f"the linear loop with the lower gain {lower:g} is unstable "
                          f"(closed-loop poles {np.round(poles, 6).tolist()}): "
                          "a linear map inside the sector destabilises the loop"}
        return num, den_t, "hurwitz", {}
    ok, poles = hurwitz(den)
    if ok:
        return num, den, "hurwitz", {}
    if den[-1] == 0.0:
        ok0, poles0 = hurwitz(den[:-1])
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
        return inf_rational(npoly.polyadd(A, q * B), Q, xg)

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
    xg = safety_grid(num, den_t)
    real_poles = [p.real for p in np.roots(den_t) if abs(p.imag) <= 1e-12 and p.real < 0]

    def sector_holds(q):
        if q > 0 and any(abs(1.0 + q * p) < 1e-9 for p in real_poles):
            return False  # the multiplier's zero -1/q would cancel a pole of G_T
        P = npoly.polyadd(A, q * B)
        if math.isinf(kappa):
            if case == "critical":  # Popov's critical case: inf_ω Re[...] > 0
                return positive_on_halfline(P) and value_at_inf(P, Q) > 0.0
            # (1 + q s) G_T strictly positive real (Khalil, Lemma 6.1)
            return positive_on_halfline(P) and (
                value_at_inf(P, Q) > 0.0
                or np.trim_zeros(Q, "b").size - np.trim_zeros(P, "b").size == 1)
        return positive_on_halfline(npoly.polyadd(kappa * P, Q))

    if popov:
        q_best, m_best, x_best, qs, vals = _best_q(
            A, B, Q, xg, omega_scale(num, den_t), allow_zero=case == "hurwitz")
        # report the smallest scanned q that proves the sector (q = 0: the
        # circle's own multiplier), else the best one and where it fails
        q = next((float(qq) for qq, vv in zip(qs, vals, strict=True)
                  if vv + (0.0 if math.isinf(kappa) else 1.0 / kappa) > 0.0
                  and sector_holds(qq)), q_best)
    else:
        q = 0.0
        m_best, x_best = inf_rational(A, Q, xg)
    m_q, x_q = inf_rational(npoly.polyadd(A, q * B), Q, xg)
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


def _linear_verdict(G, m: float) -> dict:
    """The degenerate sector ``[m, m]`` (a one-slope, linear actuator): the loop is the
    linear loop ``1 + m G``, stable exactly when its poles are in the left half-plane;
    the criteria's sector ``(lower, upper)`` would be empty."""
    num, den = numden(G)
    ok, poles = hurwitz(np.polyadd(den, m * num))
    where = f"closed-loop poles {np.round(poles, 6).tolist()}"
    return {"holds": bool(ok), "lower": m, "upper": m, "case": "linear", "q": None,
            "margin": None, "frequency": None, "guaranteed_upper": None,
            "reason": (f"the actuator is linear (one slope, {m:g}): the loop is the linear "
                       f"loop with that gain, {'stable' if ok else 'not stable'} ({where})")}


def _notes(cfg) -> list[str]:
    notes = []
    if cfg.sampled:
        notes.append(f"the loop is sampled (Ts = {cfg.sampling.Ts:g} s): the criteria are "
                     "for the continuous PI loop, without the hold and the delay")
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
        :func:`popov_criterion` on the actuator's sector (``{"holds": None,
        "reason": ...}`` without a sector: a backlash, a map that is zero
        everywhere; for a one-slope actuator, whose sector ``[m, m]`` the
        criteria cannot take, ``case`` ``"linear"``: ``holds`` is the
        stability of the linear loop with gain ``m``, and the guaranteed
        sector is Popov's on ``[m, ∞)``);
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
    cfg = as_config(config)
    G = loop_transfer_function(cfg, actuator_lag=actuator_lag)
    sec = actuator_sector(cfg.actuator)
    out: dict[str, Any] = {
        "G": {"num": [float(c) for c in G.num[0][0]], "den": [float(c) for c in G.den[0][0]]},
        "actuator_lag": list(actuator_lags(actuator_lag)),
        "sector": sec, "notes": _notes(cfg),
    }
    if sec["m_min"] is None:  # memory, or a map without a sector: the documented answer
        na = {"holds": None, "reason": sec["note"]}
        out.update(circle=na, popov=dict(na), guaranteed_sector=None, popov_from_zero=None)
        return out
    k1, k2 = sec["m_min"], sec["m_max"]
    if k1 == k2:  # one slope: the sector is a single gain, the loop a linear one
        out["circle"] = _linear_verdict(G, k1)
        out["popov"] = dict(out["circle"])
        p = popov_criterion(G, k1, math.inf, open_lower=sec["open_sector"])
    else:
        out["circle"] = circle_criterion(G, k1, k2)
        out["popov"] = p = popov_criterion(G, k1, k2, open_lower=sec["open_sector"])
    out["guaranteed_sector"] = None if "reason" in p else {
        "lower": k1, "upper": p["guaranteed_upper"], "lower_open": p["case"] == "critical"}
    _, den = numden(G)
    out["popov_from_zero"] = (popov_criterion(G, 0.0, k2, open_lower=True)
                              if den[-1] == 0.0 else None)
    return out
