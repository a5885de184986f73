"""Limit cycles of the PI-only loop by describing functions, and their measurement.

:func:`predict_limit_cycles` solves the harmonic balance
``1 + G(jω) N(A) = 0`` of the Lur'e loop (:mod:`pwlcomp.analysis.lure`) with the
closed forms of :mod:`pwlcomp.nonlinearity.descfcn`. For an asymmetric map the integrator
shifts the actuator input by the bias that cancels the actuator's DC output
(``zero_mean_bias``), so ``N`` is the first-harmonic gain *at that bias*
(python-control's ``describing_function_response`` uses the unbiased ``N``
and can report a cycle that the integrator removes; the tests show one). A
real ``N`` (static map) needs a phase crossover of ``G``, found from a
polynomial's roots, and ``N(A) = -1/G(jω)`` is solved on an amplitude grid by
bracketing; a complex ``N`` (backlash) needs the curves ``-1/N(A)`` and
``G(jω)`` (3000 log-spaced frequencies over 9 decades) to cross, each
crossing refined by a 2-D root solve. Stability of a predicted cycle is
Loeb's criterion: a small increase of ``A`` must move the root ``s(A)`` of
``1 + G(s) N(A) = 0`` into the left half-plane, ``Re ds/dA < 0``.

How good the predictions are (the tests measure each one against a long
:func:`pwlcomp.analysis.lure.simulate_lure` run, amplitude / frequency, with
:func:`oscillation`): a saturation with two 3 s lags +0.8 % / -0.6 %, an odd
soft map with two 2 s lags +0.9 % / -0.6 %, backlash on a frictionless
inertia with a 50 ms lag -4.0 % / -3.9 %. The describing function ignores the
harmonics, and where the linear part does not filter them it misses: the
same backlash loop *without* the lag (``G = (Kp s + Ki)/(M s²)``, whose phase
stays within 90° of -180°, so the play's square-ish harmonics are not
attenuated relative to the fundamental) is predicted at ``A = 0.123``,
``ω = 5.53`` rad/s and cycles at ``A = 0.115``, ``ω = 4.18`` rad/s: amplitude
-6.7 %, frequency -24.5 %, the same with the play's time constant 1e-4 s
instead of 1e-3 s (so the method's, not the model's). A known limit of the
describing function, kept in the tests and not hidden.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, root

from .. import _validate as _v
from ..nonlinearity import check_actuator
from ..nonlinearity.describing import actuator_zero_mean_bias, biased_describing_function
from ..nonlinearity.kernels import PLAY
from ..params.paper import PaperConfig, as_config
from ._freqpoly import even_odd, mirror, omega_scale, real_nonneg_roots
from .lure import loop_transfer_function, numden

__all__ = ["phase_crossovers", "limit_cycles", "predict_limit_cycles", "oscillation",
           "real_negative_everywhere", "harmonic_caveat", "THIRD_HARMONIC_LIMIT"]

#: above this ratio ``|G(3jω)| / |G(jω)|`` at a predicted cycle the describing function's
#: prediction gets a caveat. Measured (the tests' cycles against long simulations):
#: 0.064 (saturation and soft map with two lags: within 1 %), 0.21 (backlash with a
#: 50 ms lag: -4 %), 0.28 (backlash without a lag: frequency -24.5 %)
THIRD_HARMONIC_LIMIT = 0.25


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
    num, den = numden(G)
    _, odd = even_odd(np.polymul(num, mirror(den)))
    out = []
    for x in real_nonneg_roots(odd):
        if x <= 0.0:
            continue
        w = math.sqrt(x)
        g = complex(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
        if g.real < 0.0:
            out.append(w)
    return out


def real_negative_everywhere(G) -> bool:
    """Whether ``G(jω)`` is real and negative at every frequency (phase -180° throughout).

    ``Im[num(jω) den(-jω)]`` is then identically zero: every ``ω`` is a phase
    crossover (e.g. ``Ki / (M s²)``: an undamped PI loop, ``B = 0`` and
    ``Kp = 0``), so harmonic balance holds on a continuum and no isolated cycle
    exists. :func:`phase_crossovers` lists none for it.

    Parameters
    ----------
    G : control.TransferFunction
        SISO.

    Returns
    -------
    bool

    Examples
    --------
    >>> import control as ct
    >>> real_negative_everywhere(ct.tf([1.1], [0.015, 0, 0])), real_negative_everywhere(
    ...     ct.tf([1], [1, 1]))
    (True, False)
    """
    num, den = numden(G)
    _, odd = even_odd(np.polymul(num, mirror(den)))
    if np.any(np.trim_zeros(np.asarray(odd, dtype=float))):
        return False
    w = omega_scale(num, den)
    return bool(complex(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)).real < 0.0)


def harmonic_caveat(G, cycles) -> str | None:
    """The describing function's known weakness, when a predicted cycle lies in it.

    The method keeps the first harmonic only; it is accurate where the linear
    part filters the others. Above :data:`THIRD_HARMONIC_LIMIT` of
    ``|G(3jω)| / |G(jω)|`` at a predicted cycle (a backlash on a frictionless
    inertia without a lag: 0.28) it is not, and the sentence says so.

    Parameters
    ----------
    G : control.TransferFunction
        The linear part.
    cycles : list of dict
        From :func:`limit_cycles` (``frequency``).

    Returns
    -------
    str or None
        ``None`` when every predicted cycle is in the filtered regime (or there
        is none).
    """
    num, den = numden(G)
    worst = None
    for d in cycles:
        w = d["frequency"]
        r = abs(np.polyval(num, 3j * w) / np.polyval(den, 3j * w)) / abs(
            np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
        if r > THIRD_HARMONIC_LIMIT and (worst is None or r > worst[0]):
            worst = (float(r), w)
    if worst is None:
        return None
    return (f"the linear part passes the third harmonic at {worst[0]:.2g} of the fundamental "
            f"(at {worst[1]:.4g} rad/s; the describing function keeps the first harmonic "
            f"only and is reliable below about {THIRD_HARMONIC_LIMIT:g}): expect errors of "
            "tens of percent (a backlash on a frictionless inertia without a lag is "
            "predicted at 5.53 rad/s and cycles at 4.18, -24 %); simulate to confirm "
            "(pwlcomp.analysis.simulate_lure)")


def _eff_df(actuator, dc_gain):
    """``A -> (N1(A), bias(A))``: the first-harmonic gain at the balancing bias.

    Any actuator: the DC balance and the biased describing function ask its
    kernel (a play is shift-equivariant, its balancing bias is 0).
    """
    def n_eff(A):
        b = actuator_zero_mean_bias(actuator, A, dc_gain)
        return complex(biased_describing_function(actuator, b, A)[1]), float(b)
    return n_eff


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
    k = actuator.kernel()
    if k.kind == PLAY:  # no output below the half width: start just above it
        return float(k.params[0]) * (1.0 + np.logspace(-6, 4, 600))
    # from 1e-3 of the smallest nonzero breakpoint to 1e4 of the largest (600 points over
    # 7 decades, as dense when there are more): a cycle near a breakpoint far smaller than
    # the largest is bracketed too
    c = np.abs(k.knots[k.knots != 0]) if k.knots.size else np.zeros(0)
    lo, hi = (float(c.min()), float(c.max())) if c.size else (1.0, 1.0)
    decades = math.log10(hi / lo) + 7.0
    return lo * np.logspace(-3, decades - 3, int(math.ceil(600 * decades / 7.0)))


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
    wc = omega_scale(num, den)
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
        Any actuator (a static map or a play); its closed-form describing
        function is used, taken at the bias that balances the loop at DC
        (:func:`pwlcomp.nonlinearity.describing.actuator_zero_mean_bias`, with ``G(0)``; an
        integrator in ``G`` makes it the bias of zero mean output).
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
    num, den = numden(G)
    act = check_actuator("actuator", actuator)
    dc_gain = math.inf if den[-1] == 0.0 else float(num[-1] / den[-1])
    N = _eff_df(act, dc_gain)
    amps = _amplitude_grid(act, amplitudes)
    # a static map's N is real (no cosine harmonic): a cycle needs a phase crossover
    found = (_static_balance(num, den, G, N, amps) if act._isstatic()
             else _complex_balance(num, den, N, amps))
    out: list[dict] = []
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
    cfg = as_config(config)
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
