"""The sampled inner torque loop's stability limit, shared by every discrete design.

Forward Euler of a compensator whose command integrates the torque error
``T̃ = T_des - m u_applied`` with gain ``g`` (the NN's ``v2``, the torque
loop's ``K_T``), the updated state as the command and ``d`` samples of delay,
closes the loop ``z^(d+1) - z^d + a`` with ``a = g m Ts``
(:func:`critical_gain`). Every sample-time rule of pwlcomp keeps ``a`` at
:data:`MARGIN` of the critical value on the actuator's steepest slope.

With a torque observer (:class:`~pwlcomp.params.sampling.ObserverParams`) the
torque the compensator reads is the measured one through the observer's
low-pass ``F(z) = (1 - c) z / (z - c)``, ``c = exp(-Ts/τ)``, and the loop is

    L(z) = g m_max Ts F(z) / (z^d (z - 1)).

Its rule (:func:`gain_budget` with ``tau``) keeps the sensor design's margins:
the largest ``g`` whose phase margin is at least that of the sensor design
(:func:`sensor_phase_margin`, 28.5° at ``d = 1``) and whose gain margin is at
least ``1/MARGIN``. Both margins fall as ``g`` rises (the phase and the
magnitude of ``L`` both fall with the frequency on ``(0, π)``), so the
largest admissible ``g`` is the smaller of the two limits;
:func:`inner_loop_margins` gives the margins of any ``g``. For ``τ = 0``
(``F = 1``) the rule is the sensor rule exactly: there both limits meet at
``MARGIN a*(d) / (m_max Ts)``.
"""

from __future__ import annotations

import cmath
import math

from .. import _validate as _v

__all__ = ["critical_gain", "gain_budget", "capped_gain", "MARGIN", "inner_loop_margins",
           "sensor_phase_margin"]

#: the designed gain per sample, as a share of the critical one. 0.7: damping
#: ratio 0.19 at the steepest slope with one sample of delay; accuracy improves
#: as the gain rises right up to instability, and the sine broke down at
#: 1-1.5 x critical, the square at 0.9-1.2 and a dead zone at 0.9; 0.6 left the
#: paper's 1 ms sine at 0.98 % (too close to the 1 % target), 0.5 at 1.28 %
#: (measured on the paper's, the six-segment and a dead-zone loop)
MARGIN = 0.7


def critical_gain(delay: int) -> float:
    """The largest stable gain per sample ``a*`` of the delayed inner torque loop.

    Forward Euler of ``u̇_hat = g T̃`` with ``T̃ = T_des - m u_applied``, the
    updated ``u_hat`` as the command and ``delay`` samples before it acts gives
    the characteristic polynomial ``z^(d+1) - z^d + a`` with ``a = g m Ts``.
    A root reaches the unit circle where ``a = z^d (1 - z)`` is real and
    positive: at ``z = exp(jπ/(2d+1))``, so the loop is stable for
    ``0 < a < a* = 2 sin(π / (2 (2d + 1)))``: 2 without delay, 1 with one
    sample, 0.618 with two.

    Parameters
    ----------
    delay : int
        Samples of delay, ``>= 0``.

    Returns
    -------
    float

    Examples
    --------
    >>> [round(critical_gain(d), 4) for d in (0, 1, 2)]
    [2.0, 1.0, 0.618]
    """
    return 2.0 * math.sin(math.pi / (2.0 * (2 * int(delay) + 1)))


def capped_gain(actuator, delay: int, Ts: float | None = None, tau: float | None = None
                ) -> float:
    """The capped method's largest gain per sample ``cap`` (in 1/slope units).

    ``MARGIN · critical_gain(delay) / m_max`` with ``m_max`` the
    actuator model's steepest segment slope; with a torque observer of
    ``tau > 0``, ``Ts`` times the observer's rule (:func:`gain_budget`).

    Parameters
    ----------
    actuator : Nonlinearity
        The controller's model of the actuator.
    delay : int
        Samples of computation delay.
    Ts : float, optional
        Sample time (s); needed with ``tau > 0``.
    tau : float, optional
        The torque observer's filter time constant (s); ``None``: a torque sensor.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the actuator's steepest segment slope is not ``> 0``.

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> round(capped_gain(PiecewiseLinear.from_paper(), delay=1), 12)   # 0.7 · 1 / 2
    0.35
    """
    m_max = max(actuator.segment_slopes())
    if not m_max > 0:
        raise ValueError(f"the 'capped' method needs an actuator with a positive slope, got "
                         f"{actuator!r}")
    if not tau or Ts is None:
        return gain_budget(m_max, delay, tau=tau)   # (tau > 0 without Ts: its error)
    return gain_budget(m_max, delay, Ts, tau=tau) * Ts


def gain_budget(m_max: float, delay: int, Ts: float | None = None, *,
                tau: float | None = None) -> float:
    """The rule of every sampled inner torque loop: ``MARGIN · a*(d) / (m_max Ts)``.

    The largest inner-loop gain ``g`` (1/s) that keeps ``g m_max Ts`` at
    :data:`MARGIN` of the critical gain per sample :func:`critical_gain`; the NN
    compensator's ``δ`` (:func:`~pwlcomp.compensators.design.design_for_sampling`),
    the torque loop's ``K_T`` (:func:`~pwlcomp.compensators.torque_loop.torque_loop_gain`)
    and the capped method's step (:func:`capped_gain`: ``Ts = None``, the gain
    per sample ``MARGIN · a*(d) / m_max``) all follow it. With a torque
    observer (``tau > 0``), the margin rule of the module docstring: the
    largest ``g`` with a phase margin of at least :func:`sensor_phase_margin`
    and a gain margin of at least ``1/MARGIN``.

    Parameters
    ----------
    m_max : float
        The actuator model's steepest slope, ``> 0``.
    delay : int
        Samples of computation delay.
    Ts : float, optional
        Sample time (s); ``None`` gives the budget per sample (a sensor only).
    tau : float, optional
        The torque observer's filter time constant (s); ``None`` (a torque
        sensor) or 0 give the sensor rule.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        For ``tau > 0`` without ``Ts``.

    Examples
    --------
    >>> round(gain_budget(2.0, 1, 1e-3), 9)   # the paper's actuator at 1 ms: 0.7 / (2 ms)
    350.0
    >>> [round(gain_budget(2.0, 1, 1e-3, tau=t)) for t in (0.0, 2e-3, 5e-3, 10e-3, 20e-3)]
    [350, 246, 169, 114, 71]
    """
    if tau:
        if Ts is None:
            raise ValueError(f"gain_budget needs Ts with an observer (tau = {tau!r})")
        c = math.exp(-Ts / tau)
        one = _Loop(m_max * Ts, delay, c)          # L(z) at g = 1
        w_pc = one.phase_crossover()
        w_pm = one.frequency_of_phase(-math.pi + math.radians(sensor_phase_margin(delay)))
        return min(MARGIN / one.magnitude(w_pc), 1.0 / one.magnitude(w_pm))
    if Ts is None:
        return MARGIN * critical_gain(delay) / m_max
    return MARGIN * critical_gain(delay) / (m_max * Ts)


def sensor_phase_margin(delay: int) -> float:
    """The phase margin (degrees) of the sensor design ``g = MARGIN a*(d) / (m_max Ts)``.

    ``L = a / (z^d (z - 1))`` with ``a = MARGIN a*(d)``: ``|L| = a / (2 sin(ω/2))``
    crosses 1 at ``ω_c = 2 asin(a/2)``, where the phase is
    ``-π/2 - (d + 1/2) ω_c``: the margin is ``90° - (d + 1/2) ω_c``.

    Parameters
    ----------
    delay : int
        Samples of computation delay, ``>= 0``.

    Returns
    -------
    float

    Examples
    --------
    >>> [round(sensor_phase_margin(d), 2) for d in (0, 1, 2)]
    [45.57, 28.54, 27.54]
    """
    w_c = 2.0 * math.asin(MARGIN * critical_gain(delay) / 2.0)
    return math.degrees(math.pi / 2.0 - (int(delay) + 0.5) * w_c)


class _Loop:
    """``L(e^{jω}) = k F(e^{jω}) / (e^{jωd} (e^{jω} - 1))`` on ``(0, π]``, closed forms."""

    def __init__(self, k: float, delay: int, c: float):
        self.k, self.d, self.c = k, int(delay), c

    def phase(self, w: float) -> float:
        """Unwrapped: ``arg F - d ω - (π/2 + ω/2)``, ``arg F = ω - atan2(sin ω, cos ω - c)``."""
        c = self.c
        return (w - math.atan2(math.sin(w), math.cos(w) - c)) - self.d * w - (math.pi + w) / 2.0

    def magnitude(self, w: float) -> float:
        c = self.c
        return self.k * (1.0 - c) / (math.sqrt(1.0 - 2.0 * c * math.cos(w) + c * c)
                                     * 2.0 * math.sin(w / 2.0))

    def value(self, w: float) -> complex:
        z = cmath.exp(1j * w)
        return self.k * (1.0 - self.c) * z / (z - self.c) / (z ** self.d * (z - 1.0))

    def _solve(self, f) -> float:
        """The root of a function decreasing on ``(0, π]`` with ``f(0+) > 0``; π if none."""
        lo, hi = 1e-12, math.pi
        if f(hi) >= 0.0:
            return math.pi
        for _ in range(200):                         # bisection to the last bit
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            lo, hi = (mid, hi) if f(mid) > 0.0 else (lo, mid)
        return 0.5 * (lo + hi)

    def phase_crossover(self) -> float:
        return self.frequency_of_phase(-math.pi)

    def frequency_of_phase(self, phi: float) -> float:
        return self._solve(lambda w: self.phase(w) - phi)

    def gain_crossover(self) -> float:
        return math.nan if self.magnitude(math.pi) > 1.0 else self._solve(
            lambda w: self.magnitude(w) - 1.0)


def inner_loop_margins(gain: float, m_max: float, Ts: float, delay: int = 1,
                       tau: float = 0.0) -> dict:
    """Gain and phase margins of the sampled inner torque loop ``L(z)`` of the module docstring.

    ``L(z) = g m_max Ts F(z) / (z^d (z - 1))``, ``F(z) = (1 - c) z / (z - c)``,
    ``c = exp(-Ts/τ)`` (``F = 1`` for ``τ = 0``: a torque sensor). The phase
    and magnitude are closed forms on the unit circle; the crossovers are
    found by bisection (both are monotone on ``(0, π)``).

    Parameters
    ----------
    gain : float
        The inner-loop gain ``g`` (1/s), ``> 0``.
    m_max : float
        The actuator model's steepest slope, ``> 0``.
    Ts : float
        Sample time (s), ``> 0``.
    delay : int
        Samples of computation delay, ``>= 0``.
    tau : float
        The torque observer's filter time constant (s), ``>= 0``.

    Returns
    -------
    dict
        ``gain_margin`` (``1/|L|`` where the phase is -180°), ``phase_margin``
        (degrees; NaN when ``|L|`` stays above 1), ``w_phase_crossover`` and
        ``w_gain_crossover`` (rad/s), ``critical_gain`` (the ``g`` of gain
        margin 1, 1/s).

    Raises
    ------
    ValueError, TypeError
        For a bad argument (each names it).

    Examples
    --------
    >>> m = inner_loop_margins(350.0, 2.0, 1e-3, delay=1)
    >>> round(m["gain_margin"], 6), round(m["phase_margin"], 2), round(m["critical_gain"], 6)
    (1.428571, 28.54, 500.0)
    >>> round(inner_loop_margins(245.7, 2.0, 1e-3, 1, tau=2e-3)["phase_margin"], 2)
    28.54
    """
    gain = _v.real("gain", gain, positive=True)
    m_max = _v.real("m_max", m_max, positive=True)
    Ts = _v.real("Ts", Ts, positive=True)
    delay = _v.integer("delay", delay, minimum=0)
    tau = _v.real("tau", tau, nonnegative=True)
    c = math.exp(-Ts / tau) if tau > 0.0 else 0.0
    loop = _Loop(gain * m_max * Ts, delay, c)
    w_pc, w_gc = loop.phase_crossover(), loop.gain_crossover()
    gm = 1.0 / loop.magnitude(w_pc)
    pm = math.nan if math.isnan(w_gc) else math.degrees(math.pi + loop.phase(w_gc))
    return {"gain_margin": gm, "phase_margin": pm, "w_phase_crossover": w_pc / Ts,
            "w_gain_crossover": w_gc / Ts, "critical_gain": gain * gm}
