"""The sampled inner torque loop's stability limit, shared by every discrete design.

Forward Euler of a compensator whose command integrates the torque error
``T̃ = T_des - m u_applied`` with gain ``g`` (the NN's ``v2``, the torque
loop's ``K_T``), the updated state as the command and ``d`` samples of delay,
closes the loop ``z^(d+1) - z^d + a`` with ``a = g m Ts``
(:func:`critical_gain`). Every sample-time rule of pwlcomp keeps ``a`` at
:data:`MARGIN` of the critical value on the actuator's steepest slope.
"""

from __future__ import annotations

import math

__all__ = ["critical_gain", "gain_budget", "capped_gain", "MARGIN"]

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


def capped_gain(actuator, delay: int) -> float:
    """The capped method's largest gain per sample ``cap`` (in 1/slope units).

    ``MARGIN · critical_gain(delay) / m_max`` with ``m_max`` the
    actuator model's steepest segment slope.

    Parameters
    ----------
    actuator : Nonlinearity
        The controller's model of the actuator.
    delay : int
        Samples of computation delay.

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
    return gain_budget(m_max, delay)


def gain_budget(m_max: float, delay: int, Ts: float | None = None) -> float:
    """The rule of every sampled inner torque loop: ``MARGIN · a*(d) / (m_max Ts)``.

    The largest inner-loop gain ``g`` (1/s) that keeps ``g m_max Ts`` at
    :data:`MARGIN` of the critical gain per sample :func:`critical_gain`; the NN
    compensator's ``δ`` (:func:`~pwlcomp.compensators.design.design_for_sampling`),
    the torque loop's ``K_T`` (:func:`~pwlcomp.compensators.torque_loop.torque_loop_gain`)
    and the capped method's step (:func:`capped_gain`: ``Ts = None``, the gain
    per sample ``MARGIN · a*(d) / m_max``) all follow it.

    Parameters
    ----------
    m_max : float
        The actuator model's steepest slope, ``> 0``.
    delay : int
        Samples of computation delay.
    Ts : float, optional
        Sample time (s); ``None`` gives the budget per sample.

    Returns
    -------
    float

    Examples
    --------
    >>> round(gain_budget(2.0, 1, 1e-3), 9)   # the paper's actuator at 1 ms: 0.7 / (2 ms)
    350.0
    """
    if Ts is None:
        return MARGIN * critical_gain(delay) / m_max
    return MARGIN * critical_gain(delay) / (m_max * Ts)
