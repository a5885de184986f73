"""The actuator kernels: the one place the actuator maths is written.

Pure, jitable functions (:mod:`pwlcomp._jit`): the block diagram calls them
from Python, the fused backend compiles them in. An actuator model
(:class:`pwlcomp.Nonlinearity`) hands its data to them as an
:class:`ActuatorKernel` (and its fixed inverse as an :class:`InverseKernel`);
:func:`actuator_output`, :func:`actuator_rate` and :func:`inverse_output`
dispatch on the kernel's kind.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._jit import jitable

__all__ = [
    "ActuatorKernel",
    "InverseKernel",
    "STATIC_MAP",
    "PLAY",
    "N_PARAMS",
    "N_INVERSE_PARAMS",
    "BACKLASH_INVERSE_DELTA",
    "as_arrays",
    "pwl_map",
    "inverse_map",
    "backlash_output",
    "backlash_rate",
    "backlash_inverse",
    "actuator_output",
    "actuator_rate",
    "inverse_output",
    "actuator_sample",
]

#: kernel kinds: a static piecewise-linear map, or a play (backlash) with memory
STATIC_MAP, PLAY = 0, 1
#: number of kind-specific parameters of each kernel kind (ActuatorKernel.params)
N_PARAMS = {STATIC_MAP: 0, PLAY: 3}
#: ... and of each inverse kind (InverseKernel.params)
N_INVERSE_PARAMS = {STATIC_MAP: 2, PLAY: 3}
#: width of the smooth sign of the backlash inverse, in units of dT_des/dt
BACKLASH_INVERSE_DELTA = 1e-3


class ActuatorKernel(NamedTuple):
    """What both backends compute an actuator from (:func:`actuator_output`).

    ``kind`` is :data:`STATIC_MAP` (``T = pwl_map(u, knots, values, slopes)``)
    or :data:`PLAY` (``T = clamp(m, band(u))`` with the memory ``m`` a state,
    ``params = (half_width, slope, time_constant)``). Arrays are float64;
    unused ones are empty (``slopes`` has at least one element).
    """

    kind: int
    knots: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    params: np.ndarray


class InverseKernel(NamedTuple):
    """What the fixed inverse of mode ``"inverse"`` computes from (:func:`inverse_output`).

    :data:`STATIC_MAP`: ``u = inverse_map(T_des, knots, values, slopes, *params)``
    with ``params = (gap_lo, gap_hi)``; :data:`PLAY`: the backlash right-inverse
    with ``params = (half_width, slope, delta)``, fed by the rate of ``T_des``.
    """

    kind: int
    knots: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    params: np.ndarray


def as_arrays(*items) -> tuple[np.ndarray, ...]:
    """Each item as a contiguous 1-d float64 array (the kernels' data type).

    Parameters
    ----------
    *items : array_like

    Returns
    -------
    tuple of numpy.ndarray
    """
    return tuple(np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1)) for a in items)


@jitable
def pwl_map(u, knots, values, slopes):
    """Evaluate a continuous piecewise-linear map.

    ``knots`` (K, increasing) are the breakpoints, ``values`` (K) the map at
    the knots and ``slopes`` (K + 1) the slope of each segment, leftmost
    first. Beyond the outer knots the end segments extend linearly. With
    ``K = 0`` the map is ``slopes[0] * u``. Works on a float or an array (the
    fused backend compiles the scalar form).
    """
    if knots.shape[0] == 0:
        return slopes[0] * u
    j = np.searchsorted(knots, u, side="right")
    a = np.maximum(j - 1, 0)
    return values[a] + slopes[j] * (u - knots[a])


@jitable
def inverse_map(T, knots, values, slopes, gap_lo, gap_hi):
    """A (right-)inverse: ``pwl_map`` plus a jump ``gap_lo``/``gap_hi`` across 0.

    ``gap_lo = gap_hi = 0`` for a continuous inverse; a dead-zone's right
    inverse jumps from ``left`` to ``right`` as ``T`` crosses zero.
    """
    return pwl_map(T, knots, values, slopes) + gap_hi * (T > 0) + gap_lo * (T < 0)


@jitable
def backlash_output(m, u, half_width, slope):
    """Backlash (play) output: the memory ``m`` clamped into the contact band.

    The band is ``[slope (u - half_width), slope (u + half_width)]``: inside
    it the gears are out of contact and ``T`` holds; at its edges ``T``
    follows ``u`` with ``slope``.
    """
    lo = slope * (u - half_width)
    hi = slope * (u + half_width)
    return min(max(m, lo), hi)


@jitable
def backlash_rate(m, u, half_width, slope, tau):
    """``dm/dt``: the memory relaxes onto the output with time constant ``tau``."""
    return (backlash_output(m, u, half_width, slope) - m) / tau


@jitable
def backlash_inverse(T_des, rate, half_width, slope, delta):
    """Right-inverse of backlash: ``u = T_des/slope + half_width sgn(dT_des/dt)``.

    The sign of the demand's rate says which side of the play must be in
    contact; ``tanh(rate / delta)`` smooths it (``delta`` in units of the
    rate; 0 is the exact sign).
    """
    if delta > 0.0:
        s = np.tanh(rate / delta)
    else:
        s = np.sign(rate)
    return T_des / slope + half_width * s


@jitable
def actuator_output(kind, m, u, knots, values, slopes, params):
    """``T`` of an actuator kernel for memory ``m`` (ignored when static) and input ``u``."""
    if kind == PLAY:
        return backlash_output(m, u, params[0], params[1])
    return pwl_map(u, knots, values, slopes)


@jitable
def actuator_rate(kind, m, u, knots, values, slopes, params):
    """``dm/dt`` of an actuator kernel's memory (0 for a static map)."""
    if kind == PLAY:
        return backlash_rate(m, u, params[0], params[1], params[2])
    return 0.0


@jitable
def inverse_output(kind, T_des, rate, knots, values, slopes, params):
    """``u`` of a fixed inverse kernel; ``rate`` is ``dT_des/dt`` (used by the play's)."""
    if kind == PLAY:
        return backlash_inverse(T_des, rate, params[0], params[1], params[2])
    return inverse_map(T_des, knots, values, slopes, params[0], params[1])


@jitable
def actuator_sample(kind, m, u, knots, values, slopes, params, Ts):
    """``(T, m_next)`` over one sample interval with ``u`` held (zero-order hold).

    A static map's output is ``P(u)``, constant. A play's band is constant
    too, so its output ``clamp(m, band(u))`` is constant over the interval
    and its memory relaxes exactly: ``m_next = T + (m - T) exp(-Ts / tau)``
    (the solution of ``dm/dt = (T - m)/tau`` with ``T`` fixed).
    """
    T = actuator_output(kind, m, u, knots, values, slopes, params)
    if kind == PLAY:
        return T, T + (m - T) * math.exp(-Ts / params[2])
    return T, m
