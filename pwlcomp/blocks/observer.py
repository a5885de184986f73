"""The torque observer from the measured speed: kernel, coefficients, sampled block.

A drive without a torque sensor estimates the torque that accelerated the plant
over the last sample from the speed measured at this sample and the last one:
the zero-order-hold step of the model plant ``M̂ ẇ + B̂ w = T`` is
``w_k = â w_{k-1} + (1 - â) T / B̂`` with ``â = exp(-B̂ Ts / M̂)``, inverted::

    T_raw = B̂ (w_k - â w_{k-1}) / (1 - â),
    T̂_k   = c T̂_{k-1} + (1 - c) T_raw,          c = exp(-Ts / τ)  (0 for τ = 0)

the second line a first-order low-pass of time constant ``τ`` against the
speed noise (``F(z) = (1 - c) z / (z - c)``: no extra sample of delay). With
the exact plant and ``τ = 0`` the estimate is the torque held over the last
interval, exactly what a torque sensor reads at ``t_k``
(:mod:`pwlcomp.loops.sampled`); under a load ``T_d`` and friction ``T_f`` it
is ``T - T_d - T_f``, the torque that actually accelerates the plant.

:func:`observer_step` is the one place of the equation: the sampled block
below, the digital controller's step (:func:`pwlcomp.loops.discrete.controller_step`,
compiled into the fused sampled loop) and the exported C call it (the C is
tested bit for bit against the Python step).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jitable
from ..params.paper import PaperConfig, observer_plant, sampling_of

__all__ = ["observer_step", "observer_coefficients", "torque_observer", "OBSERVER_STATES"]

#: the observer's states, in order: the last measured speed, the last estimate
OBSERVER_STATES = ("w_prev", "T_hat")


@jitable
def observer_step(w, w_prev, T_prev, a, gain, c):
    """``T̂_k = c T̂_{k-1} + (1 - c) gain (w_k - a w_{k-1})`` (module docstring).

    Parameters
    ----------
    w : float
        The measured speed at this sample, ``w_k``.
    w_prev : float
        The measured speed at the last sample, ``w_{k-1}``.
    T_prev : float
        The last estimate ``T̂_{k-1}``.
    a, gain, c : float
        ``â``, ``B̂ / (1 - â)`` and the low-pass's ``c``
        (:func:`observer_coefficients`).

    Returns
    -------
    float
        The estimate ``T̂_k``.

    Examples
    --------
    A plant of M = 0.015, B = 0.951 stepped 1 ms from rest under T = 1, then read back:

    >>> a, gain, c = observer_coefficients(0.015, 0.951, 1e-3, 0.0)
    >>> w1 = (1.0 - a) * 1.0 / 0.951
    >>> round(observer_step(w1, 0.0, 0.0, a, gain, c), 12)
    1.0
    """
    raw = gain * (w - a * w_prev)
    return c * T_prev + (1.0 - c) * raw


def observer_coefficients(M: float, B: float, Ts: float, tau: float) -> tuple[float, float,
                                                                              float]:
    """``(â, B̂ / (1 - â), c)`` of :func:`observer_step`.

    ``â = exp(-B Ts / M)`` (the plant step's own expression,
    :func:`~pwlcomp.blocks.servo.plant_step`), ``c = exp(-Ts / τ)``, 0 for
    ``τ = 0``.

    Parameters
    ----------
    M, B : float
        The model plant, ``M > 0``, ``B > 0``.
    Ts : float
        Sample time (s).
    tau : float
        The low-pass's time constant (s), ``>= 0``.

    Returns
    -------
    (float, float, float)

    Examples
    --------
    >>> a, gain, c = observer_coefficients(0.015, 0.951, 1e-3, 2e-3)
    >>> round(a, 6), round(gain, 4), round(c, 6)
    (0.938568, 15.4805, 0.606531)
    """
    a = math.exp(-B * Ts / M)
    c = math.exp(-Ts / tau) if tau > 0.0 else 0.0
    return a, B / (1.0 - a), c


def torque_observer(config: PaperConfig, name: str = "observer", measured_w: str = "w_m",
                    output: str = "T_hat"):
    """The observer as a discrete-time block (``dt = Ts``) of the sampled loop.

    Parameters
    ----------
    config : PaperConfig
        With ``sampling.observer`` set.
    name : str
        Block name (its states ``<name>_w_prev``, ``<name>_T_hat``).
    measured_w : str
        Its input: the measured speed.
    output : str
        Its output: the estimate ``T̂_k`` of this sample (direct feed-through).

    Returns
    -------
    control.NonlinearIOSystem
        States :data:`OBSERVER_STATES` (zero: the plant at rest); attribute ``x0``.

    Raises
    ------
    ValueError
        If ``config.sampling`` or its ``observer`` is not set.

    Examples
    --------
    >>> from pwlcomp import ObserverParams, SamplingParams
    >>> cfg = PaperConfig(sampling=SamplingParams(1e-3, observer=ObserverParams()))
    >>> torque_observer(cfg).state_labels
    ['w_prev', 'T_hat']
    """
    import control as ct  # noqa: PLC0415 - blocks only

    s = sampling_of(config)
    model = observer_plant(config)
    if model is None or s.observer_tau is None:
        raise ValueError("config.sampling.observer must be set for a torque observer, got None")
    a, gain, c = observer_coefficients(model[0], model[1], s.Ts, s.observer_tau)

    def estimate(x, u):
        return observer_step(u[0], x[0], x[1], a, gain, c)

    def updfcn(t, x, u, params):
        return np.array([u[0], estimate(x, u)])

    def outfcn(t, x, u, params):
        return np.array([estimate(x, u)])

    sys = ct.nlsys(updfcn, outfcn, inputs=[measured_w], outputs=[output],
                   states=list(OBSERVER_STATES), name=name, dt=s.Ts)
    sys.x0 = np.zeros(len(OBSERVER_STATES))
    return sys
