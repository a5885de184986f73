"""Bounds from the linear PI loop: exact L1 norms, and what a run may reach.

One routine, :func:`l1_norm`, computes the L1 norm of the impulse response
``∫₀^∞ |h(t)| dt`` of a (strictly proper) second-order transfer function in
closed form; everything else here is built on it:

* :func:`linear_bound` — the largest ``|w|`` the linear PI loop can produce for
  inputs of given sizes, for the ideal actuator and every actuator slope;
  :func:`pwlcomp.simulate` checks each finished run against it
  (:func:`check_bounded`);
* :func:`ideal_torque_bound` — the worst-case ``|T_des|`` of the ideal loop,
  the ``T_M`` of Theorem 2's bounds (:func:`pwlcomp.analysis.theorem.theorem2`).

The PI loop with actuator gain ``m`` closed around the plant
``M ẇ + B w = m T_des`` has the characteristic polynomial
``M s² + (B + m Kp) s + m Ki`` (:func:`loop_polynomial`).
"""

from __future__ import annotations

import cmath
import functools
import math
import warnings

import numpy as np

from .. import _validate as _v
from .._jit import HAVE_NUMBA
from ..errors import SimulationError, UnboundedRunWarning, UncheckedRunWarning
from ..params.paper import PaperConfig
from ..signals.faults import signal_values
from ..signals.references import SINE, SQUARE, compiled_kernel

if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func

__all__ = [
    "l1_norm",
    "discrete_l1_norm",
    "loop_polynomial",
    "fastest_time_constant",
    "linear_bound",
    "ideal_torque_bound",
    "check_bounded",
    "BOUND_FACTOR",
    "BOUND_FLOOR",
    "MAX_IMPULSE_SAMPLES",
]

#: ``max |w|`` beyond BOUND_FACTOR x linear_bound(...) (+ BOUND_FLOOR) flags a run as
#: unbounded. Measured (:readme:`Reliability`): 244 healthy runs (every mode, the
#: paper's and tutorial 03's loops, dead zone, saturation, backlash, friction,
#: feedforward, the three faults, 20 random actuators, the full design over the
#: weak-spot map) peak at 1.00 x the bound; the no-v2 runaways of the map reach
#: 3.4 to 500 x at 20 s, while no-v2 runs that do no worse than PI alone stay
#: below 1.24 x. 3 leaves a threefold margin on the healthy side.
BOUND_FACTOR = 3.0
#: absolute floor (rad/s) of that limit, for runs whose inputs are all zero
BOUND_FLOOR = 1e-6
#: the longest impulse response :func:`discrete_l1_norm` computes by default (40 MB);
#: a sampled loop that needs more has an unknown bound (``nan``), not 0
MAX_IMPULSE_SAMPLES = 5_000_000


def l1_norm(num, den) -> float:
    """``∫₀^∞ |h(t)| dt`` of ``H(s) = (b1 s + b0) / (a2 s² + a1 s + a0)``, exactly.

    ``num = (b1, b0)``, ``den = (a2, a1, a0)`` with ``a2 > 0`` (``a0 = 0`` with
    ``b0 = 0`` is the first-order ``b1 / (a2 s + a1)``). The L1 norm of the
    impulse response is the largest peak ``|y|`` that an input bounded by 1 can
    drive, so ``l1_norm * max|input|`` bounds the output of the linear system.
    Returns ``inf`` for an unstable or marginally stable ``H``, and for one
    whose closed form leaves the floating-point range (no finite bound is
    claimed then). Extreme but valid loops are evaluated without cancellation:
    the small real pole from ``p1 p2 = a0 / a2`` and the decay per half-period
    of a nearly undamped pair with ``expm1`` (``M = 1e300`` or a slope of
    ``1e-16`` used to divide by zero here).

    Parameters
    ----------
    num : (float, float)
        ``(b1, b0)``, the numerator's coefficients, highest power first.
    den : (float, float, float)
        ``(a2, a1, a0)``, the denominator's, ``a2 > 0``.

    Returns
    -------
    float
        The L1 norm (``inf`` if ``H`` is not asymptotically stable, or has an
        integrator that ``num`` does not cancel).

    Raises
    ------
    ValueError
        If ``a2 <= 0``.

    Examples
    --------
    >>> round(l1_norm((0.0, 2.0), (1.0, 3.0, 2.0)), 12)   # 2/((s+1)(s+2)) >= 0: H(0)
    1.0
    """
    b1, b0 = map(float, num)
    a2, a1, a0 = map(float, den)
    if not a2 > 0:
        raise ValueError(f"den[0] must be > 0, got {a2!r}")
    try:
        n = _l1_closed_form(b1, b0, a2, a1, a0)
    except (ZeroDivisionError, OverflowError):  # beyond the float range: no finite bound
        return math.inf
    return n if math.isfinite(n) else math.inf


def _l1_closed_form(b1, b0, a2, a1, a0) -> float:
    """:func:`l1_norm` for checked float coefficients (may raise on float overflow)."""
    if a0 == 0.0:
        if b0 != 0.0:
            return math.inf  # an integrator
        return abs(b1) / a1 if a1 > 0 else math.inf
    if not (a1 > 0 and a0 > 0):
        return math.inf
    disc = a1 * a1 - 4.0 * a2 * a0
    scale = a1 / (2.0 * a2)
    if disc < 0:  # complex poles s = sig ± j om
        sig, om = -scale, math.sqrt(-disc) / (2.0 * a2)
        p = complex(sig, om)
        r = (b1 * p + b0) / (a2 * (p - p.conjugate()))
        amp, phi = 2.0 * abs(r), cmath.phase(r)   # h = amp e^{sig t} cos(om t + phi)

        def F(a, b):  # ∫_a^b h
            def g(x):
                return math.exp(sig * x) * (sig * math.cos(om * x + phi)
                                            + om * math.sin(om * x + phi))
            return amp * (g(b) - g(a)) / (sig * sig + om * om)

        t0 = ((math.pi / 2 - phi) % math.pi) / om  # first zero of the cosine
        half = math.pi / om
        one_minus_q = -math.expm1(sig * half)     # each half-period shrinks by q
        return abs(F(0.0, t0)) + abs(F(t0, t0 + half)) / one_minus_q
    root = math.sqrt(disc) / (2.0 * a2)
    if root <= 1e-6 * scale:  # a double pole p: h = (c0 + c1 t) e^{pt}
        p = -scale
        c0, c1 = b1 / a2, (b1 * p + b0) / a2

        def F(a, b):
            def g(x):
                return 0.0 if math.isinf(x) else math.exp(p * x) * ((c0 + c1 * x) / p
                                                                     - c1 / (p * p))
            return g(b) - g(a)

        ts = -c0 / c1 if c1 != 0 else -1.0
    else:  # two real poles: h = r1 e^{p1 t} + r2 e^{p2 t}
        p1 = -scale - root
        p2 = a0 / (a2 * p1)  # = -scale + root, without its cancellation for a0 << a1²
        r1 = (b1 * p1 + b0) / (a2 * (p1 - p2))
        r2 = (b1 * p2 + b0) / (a2 * (p2 - p1))

        def F(a, b):
            def g(x):
                return 0.0 if math.isinf(x) else (r1 * math.exp(p1 * x) / p1
                                                  + r2 * math.exp(p2 * x) / p2)
            return g(b) - g(a)

        ts = (math.log(-r2 / r1) / (p1 - p2)) if r1 != 0 and r2 / r1 < 0 else -1.0
    if ts > 0:  # h changes sign once, at ts
        return abs(F(0.0, ts)) + abs(F(ts, math.inf))
    return abs(F(0.0, math.inf))


def loop_polynomial(M: float, B: float, Kp: float, Ki: float, m: float):
    """``(M, B + m Kp, m Ki)``: the PI loop's characteristic polynomial, highest power first.

    Parameters
    ----------
    M, B : float
        Plant inertia and damping.
    Kp, Ki : float
        PI gains.
    m : float
        Actuator gain.

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> loop_polynomial(1.0, 2.0, 3.0, 4.0, 0.5)
    (1.0, 3.5, 2.0)
    """
    return (M, B + m * Kp, m * Ki)


def fastest_time_constant(config: PaperConfig) -> float:
    """``1 / max |Re p|`` over the poles ``p`` of the linear PI loop, ideal actuator and
    every actuator slope: how fast the loop's quickest transient decays (s).

    After a jump of the reference the deviation of a compensated loop from the ideal
    one lives on this time scale (the paper's loop: 9.8 ms, slope 2), so an output
    grid coarser than about half of it samples that transient without resolving it
    (:func:`pwlcomp.metrics` says so).

    Parameters
    ----------
    config : PaperConfig
        Plant (with the friction's viscous part), PI gains and actuator.

    Returns
    -------
    float
        Seconds; ``nan`` if no slope gives a decaying pole.

    Examples
    --------
    >>> round(fastest_time_constant(PaperConfig()) * 1e3, 2)
    9.81
    """
    p, pi = config.plant, config.pi
    B = p.B + (p.friction.viscous if p.friction is not None else 0.0)
    rates = [-float(np.real(r)) for m in {1.0, *config.actuator.segment_slopes()}
             for r in np.roots(loop_polynomial(p.M, B, pi.Kp, pi.Ki, m)) if np.real(r) < 0]
    return 1.0 / max(rates) if rates else math.nan


@functools.lru_cache(maxsize=4096)
def _loop_l1(M, B, Kp, Ki, m):
    """L1 norms of the linear PI loop with actuator gain ``m``: ``w_d -> w`` and
    a torque at the plant input ``-> w``."""
    den = loop_polynomial(M, B, Kp, Ki, m)
    return l1_norm((m * Kp, m * Ki), den), l1_norm((1.0, 0.0), den)


def discrete_l1_norm(num, den, *, max_samples: int = MAX_IMPULSE_SAMPLES) -> float:
    """``Σ_k |h_k|`` of the causal discrete system ``num(z) / den(z)`` (powers of z, highest first).

    The impulse response is computed (the recurrence ``scipy.signal.lfilter``
    runs, compiled: :func:`_impulse_l1`) until it has decayed by 30 of its
    slowest time constants (``|z|^k <= e^-30``); the tail
    beyond is below 1e-13 of the sum. Returns ``inf`` if a pole lies on or
    outside the unit circle (the norm is infinite), and ``nan`` if the decay
    would take more than ``max_samples`` samples (the norm is finite but not
    computed: a sample time far shorter than the slowest time constant, e.g.
    the paper's loop at ``Ts = 2e-6`` s, whose slow pole needs 1.7e7 samples).

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients, ``len(num) <= len(den)`` (causal), ``den[0] != 0``.
    max_samples : int
        The longest impulse response computed.

    Returns
    -------
    float
        The L1 norm (``inf`` or ``nan`` as above).

    Raises
    ------
    ValueError
        If the system is not causal or ``den[0] == 0``.

    Examples
    --------
    >>> round(discrete_l1_norm([0.5], [1.0, -0.5]), 12)   # 0.5 + 0.25 + 0.125 + ...
    1.0
    """
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if len(num) > len(den) or den[0] == 0:
        raise ValueError(f"num/den must be causal with den[0] != 0, got {num!r} / {den!r}")
    r = float(np.max(np.abs(np.roots(den)))) if len(den) > 1 else 0.0
    if not r < 1.0:
        return math.inf
    n = 2 + (int(math.ceil(30.0 / -math.log(r))) if r > 0 else len(den))
    if n > max_samples:
        return math.nan  # unknown: finite, but not computed
    b = np.concatenate((np.zeros(len(den) - len(num)), num))
    return float(_impulse_l1(b / den[0], den / den[0], n))


@njit(cache=True)
def _impulse_l1(b, a, n):
    """``Σ_{k<n} |h_k|``, ``h`` the impulse response of ``b(z)/a(z)`` (``a[0] = 1``,
    ``len(b) == len(a)``): ``h_k = b_k - Σ_{i>=1} a_i h_{k-i}``, lfilter's recurrence,
    with the last ``len(a) - 1`` outputs kept (no array of ``n``: a 5e6-sample response
    costs no memory; 0.3 ms -> 0.03 ms for the 33 000 samples of the paper's loop)."""
    m = a.shape[0]
    past = np.zeros(max(m - 1, 1))          # past[i] = h_{k-1-i}
    total = 0.0
    for k in range(n):
        h = b[k] if k < m else 0.0
        for i in range(1, m):
            h -= a[i] * past[i - 1]
        total += abs(h)
        for i in range(m - 2, 0, -1):
            past[i] = past[i - 1]
        past[0] = h
    return total


@functools.lru_cache(maxsize=4096)
def _sampled_loop_l1(M, B, Kp, Ki, m, Ts, delay, which):
    """An L1 norm of the sampled linear PI loop with actuator gain ``m`` (at the samples):
    ``which = "h"``: ``w_d -> w``; ``"g"``: a held plant-input torque ``-> w`` (each
    computed only when asked: an impulse response of up to 30 slow time constants).

    Plant (ZOH): ``w+ = a w + b T``, ``a = exp(-B Ts/M)``, ``b = (1 - a)/B``
    (``Ts/M`` for ``B = 0``); PI (forward Euler): ``(Kp (z - 1) + Ki Ts)/(z - 1)``;
    the delay ``z^-d``. The loop gain is ``m b (Kp z + Ki Ts - Kp) / ((z - a)(z - 1) z^d)``.
    """
    a = math.exp(-B * Ts / M)
    b = (1.0 - a) / B if B > 0 else Ts / M
    if m == 0.0:  # no torque reaches the plant: the loop is open, w_d -> w is 0, and the
        # torque's path is the plant alone, b / (z - a) (the (z - 1) z^d of the loop's
        # polynomial cancels exactly; left in, the PI's pole at 1 read as unbounded)
        if which == "h":
            return 0.0
        return b / (1.0 - a) if a < 1.0 else math.inf
    # (z - a)(z - 1) z^d + m b (Kp z + Ki Ts - Kp), written out (the same coefficients as
    # numpy's polymul and polyadd give, without their poly1d round trips)
    open_num = m * b * np.array([Kp, Ki * Ts - Kp])
    den = np.zeros(3 + delay)
    den[:3] = (1.0, -1.0 - a, a)
    den[-2:] += open_num
    if which == "h":
        return discrete_l1_norm(open_num, den)
    num = np.zeros(2 + delay)
    num[:2] = (b, -b)                                    # b (z - 1) z^d
    return discrete_l1_norm(num, den)


def linear_bound(config: PaperConfig, w_d_max: float, *, torque_max: float = 0.0,
                 demand_max: float = 0.0, actuators=(), ideal_only: bool = False) -> float:
    """The largest ``|w|`` the linear PI loop can produce for inputs of these sizes.

    For the ideal actuator (gain 1) and for every slope ``m`` of the config's
    actuator (and of ``actuators``), the loop ``M ẇ + (B + F_v) w = m T_des +
    d``, ``T_des = Kp e + Ki ∫e`` is linear; its peak ``|w|`` is at most
    ``‖H_m‖₁ · w_d_max + ‖G_m‖₁ · (torque_max + m · demand_max)`` where
    ``H_m: w_d → w`` and ``G_m``: plant-input torque ``→ w`` (:func:`l1_norm`).
    The maximum over the slopes is returned. For a sampled loop
    (``config.sampling`` set) the same holds at the sample instants, with the
    L1 norms of the sampled linear loop (:func:`discrete_l1_norm`: ZOH plant,
    forward-Euler PI, the computation delay). A nonlinear loop whose slopes stay
    in that set is not bound by it in theory, but a healthy one stays close
    (:readme:`Reliability`), which is what :func:`~pwlcomp.simulate`'s check uses.

    Parameters
    ----------
    config : PaperConfig
        Plant and PI gains, and the actuator whose slopes count.
    w_d_max : float
        ``max |w_d|`` plus ``max |n_w|`` (sensor noise enters with ``w_d``).
    torque_max : float
        Bound on torques at the plant input: ``|T_d|``, Coulomb friction,
        ``|n_T|``, a backlash's initial output.
    demand_max : float
        Bound on torques added to ``T_des`` (feedforward ``f̂``, ``v1``).
    actuators : sequence of Nonlinearity
        More actuators whose slopes count (an :class:`~pwlcomp.ActuatorChange`).
    ideal_only : bool
        Only the ideal actuator (mode ``'linear'``).

    Returns
    -------
    float
        ``inf`` if some slope leaves the linear loop unstable or undamped (no
        finite bound exists); ``nan`` if a norm cannot be computed (a sampled
        loop whose impulse response decays over more than
        :data:`MAX_IMPULSE_SAMPLES` samples,
        :func:`discrete_l1_norm`): the bound is then unknown, never taken as
        0. An input of size 0 contributes nothing, whatever the norm it goes
        through (``inf · 0`` is not ``nan`` here).

    Examples
    --------
    >>> from pwlcomp import PaperConfig
    >>> round(linear_bound(PaperConfig(), 1.0), 3)
    1.0
    """
    p, pi = config.plant, config.pi
    B = p.B + (p.friction.viscous if p.friction is not None else 0.0)
    slopes = {1.0}
    if not ideal_only:
        for a in (config.actuator, *actuators):
            slopes.update(a.segment_slopes())
    bounds = []
    for m in slopes:
        if not math.isfinite(m):
            return math.inf
        torque = torque_max + m * demand_max
        if config.sampling is None:
            h, g = _loop_l1(p.M, B, pi.Kp, pi.Ki, m)
        else:  # only the norms whose input is not 0
            args = (p.M, B, pi.Kp, pi.Ki, m, config.sampling.Ts, config.sampling.delay)
            h = _sampled_loop_l1(*args, "h") if w_d_max != 0 else 0.0
            g = _sampled_loop_l1(*args, "g") if torque != 0 else 0.0
        bounds.append(_times(h, w_d_max) + _times(g, torque))
    if math.inf in bounds:  # infinite for one slope: no finite bound, known or not
        return math.inf
    if any(math.isnan(b) for b in bounds):  # max() would drop a nan: unknown stays unknown
        return math.nan
    return max(bounds)


def _times(norm: float, size: float) -> float:
    """``norm * size``; an input of size 0 gives 0 even through an infinite or unknown norm."""
    return 0.0 if size == 0 else norm * size


def ideal_torque_bound(config: PaperConfig | None = None, theta_d: float = 1.0) -> float:
    """Worst-case ``|T_des|`` of the ideal loop (slope 1) for ``|w_d| <= theta_d``.

    The L∞-induced gain of the linear ``w_d -> T_des`` system of the loop
    linearised at rest, in closed form: with ``C = Kp + Ki/s`` and the plant
    ``1/(M s + B_0)`` (``B_0 = B`` plus the friction's slope at ``w = 0``),
    ``T_des/w_d = C/(1 + C P) = Kp + ((Ki M - Kp²) s + Ki (B_0 - Kp)) /
    (M s² + (B_0 + Kp) s + Ki)``: its direct feedthrough ``|Kp|`` plus the
    :func:`l1_norm` of the strictly proper rest.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (paper's by default).
    theta_d : float
        Bound on the reference, ``> 0``.

    Returns
    -------
    float
        The bound ``T_M`` (``inf`` if the ideal loop is not stable).

    Raises
    ------
    TypeError, ValueError
        For a ``config`` that is not a :class:`~pwlcomp.PaperConfig` (or
        ``None``), or a ``theta_d`` that is not a positive real.

    Examples
    --------
    >>> round(ideal_torque_bound(), 4)
    1.0367
    """
    cfg = _v.instance("config", config, PaperConfig, default=PaperConfig)
    theta_d = _v.real("theta_d", theta_d, positive=True)
    p, Kp, Ki = cfg.plant, cfg.pi.Kp, cfg.pi.Ki
    B0 = p.B
    if p.friction is not None:  # d/dw of Fc tanh(w/vs) + Fv w at w = 0
        B0 += p.friction.viscous + p.friction.coulomb / p.friction.velocity_scale
    rest = l1_norm((Ki * p.M - Kp * Kp, Ki * (B0 - Kp)), loop_polynomial(p.M, B0, Kp, Ki, 1.0))
    return theta_d * (abs(Kp) + rest)


def check_bounded(resp, scenario, on_unbounded) -> None:
    """Attach ``bounded``, ``max_abs_w``, ``w_bound``, ``w_limit`` to a finished run.

    Then warn (:class:`~pwlcomp.UnboundedRunWarning`) or raise
    (:class:`~pwlcomp.SimulationError`) per ``on_unbounded`` if ``max |w|``
    exceeds ``BOUND_FACTOR * linear_bound(...) + BOUND_FLOOR``.

    The size of the reference is the largest ``|w_d|`` on the output grid,
    and for a continuous loop at least a :class:`~pwlcomp.Sine`'s or
    :class:`~pwlcomp.Square`'s amplitude (the loop sees the whole signal, the
    grid only its samples: a sine above the grid's Nyquist frequency can be
    near 0 at every sample). A sampled loop reads ``w_d`` at its samples only,
    which are the grid.

    When the bound cannot be computed (:func:`linear_bound` is ``nan``) the
    run is not checked: ``bounded`` is ``None``, ``w_bound`` and ``w_limit``
    are ``nan``, and (unless ``on_unbounded='ignore'``) an
    :class:`~pwlcomp.UncheckedRunWarning` says why; it is never flagged
    unbounded against a bound of 0.

    Parameters
    ----------
    resp : control.TimeResponseData
        The run (outputs ``w`` and ``w_d``).
    scenario : pwlcomp.loops.scenario.Scenario
        What was run: its configuration, its mode (``'linear'`` counts the
        ideal actuator only), its reference (for the feedforward's size), its
        load disturbance (with ``breaks``), its sensor noise and its actuator
        change (the new actuator's slopes count too).
    on_unbounded : {'warn', 'raise', 'ignore'}
        What to do with an unbounded run.

    Raises
    ------
    SimulationError
        With ``on_unbounded='raise'``, for an unbounded run.

    Warns
    -----
    UnboundedRunWarning
        With ``on_unbounded='warn'``, for an unbounded run.
    UncheckedRunWarning
        With ``on_unbounded='warn'`` or ``'raise'``, when the bound is unknown.
    """
    cfg, mode, ref = scenario.config, scenario.mode, scenario.reference
    disturbance, noise, change = scenario.disturbance, scenario.noise, scenario.actuator_change
    t = np.asarray(resp.time, dtype=float)
    w = np.abs(np.asarray(resp.outputs["w"], dtype=float))
    w_d_max = _reference_size(resp, cfg, ref)
    torque = 0.0
    if disturbance is not None:
        points = np.unique(np.concatenate([t, disturbance.breaks(float(t[-1]))]))
        torque += float(np.max(np.abs(signal_values(disturbance, points))))
    if noise is not None:
        n = np.abs(signal_values(noise, t))
        w_d_max += float(n[0].max())
        torque += float(n[1].max())
    fr = cfg.plant.friction
    if fr is not None:
        torque += fr.coulomb
    torque += cfg.actuator.rest_output_bound()
    if cfg.sampling is not None:  # a quantised measurement is off by at most half a quantum
        w_d_max += 0.5 * cfg.sampling.w_quantum
        torque += 0.5 * cfg.sampling.T_quantum
    demand = cfg.pi.robust_gain
    if cfg.pi.feedforward:
        Bf = cfg.plant.B + (fr.viscous if fr is not None else 0.0)
        Fc = fr.coulomb if fr is not None else 0.0
        demand += max(cfg.plant.M * abs(dwd) + Bf * abs(wd) + Fc
                      for wd, dwd in (ref(s) for s in t))
    # mode linear has the ideal actuator only (a change does not reach it)
    bound = linear_bound(cfg, w_d_max, torque_max=torque, demand_max=demand,
                         actuators=() if change is None else (change.actuator,),
                         ideal_only=mode == "linear")
    limit = BOUND_FACTOR * bound + BOUND_FLOOR
    i = int(np.argmax(w))
    resp.max_abs_w, resp.w_bound, resp.w_limit = float(w[i]), float(bound), float(limit)
    if math.isnan(bound):  # unknown: not checked, and said so
        resp.bounded = None
        if on_unbounded != "ignore":
            warnings.warn(f"mode {mode!r}: run not checked for bounded-ness: {_why_unknown(cfg)}",
                          UncheckedRunWarning, stacklevel=3)
        return
    resp.bounded = bool(w[i] <= limit)
    if resp.bounded or on_unbounded == "ignore":
        return
    msg = (f"unbounded run: max |w| = {w[i]:.4g} rad/s at t = {t[i]:.4g} s is more than "
           f"{BOUND_FACTOR:g} x {bound:.4g} rad/s, the most the linear PI loop could produce "
           "for this reference, disturbance and noise")
    comp = cfg.compensator
    if mode == "nn" and not comp.use_robust:
        msg += (f"; the compensator without v2 (use_robust=False, K_b = {comp.Kb:g}) is known "
                "to run away (README, 'Reliability'): keep v2 or raise K_b")
    if on_unbounded == "raise":
        raise SimulationError(mode, float(t[i]), msg)
    warnings.warn(f"mode {mode!r}: {msg}", UnboundedRunWarning, stacklevel=3)


def _reference_size(resp, cfg, ref) -> float:
    """``max |w_d|`` for the bound: the grid's, and a built-in reference's amplitude too
    for a continuous loop (which sees the reference between the grid's samples)."""
    size = float(np.max(np.abs(np.asarray(resp.outputs["w_d"], dtype=float))))
    if cfg.sampling is None:
        kernel = compiled_kernel(ref)
        if kernel is not None and kernel[0] in (SINE, SQUARE):  # amplitude first, both
            size = max(size, abs(kernel[1][0]))
    return size


def _why_unknown(cfg) -> str:
    """Why :func:`linear_bound` is unknown for ``cfg`` (a sampled loop's slow decay)."""
    return (f"the linear bound is unknown: the sampled linear loop's impulse response at "
            f"sampling.Ts = {cfg.sampling.Ts:g} s decays over more than "
            f"{MAX_IMPULSE_SAMPLES:.0e} samples (its slowest pole is slow for this sample "
            "time), so its L1 norm is not computed; a longer Ts, or the continuous loop "
            "(no [sampling]), is checked")
