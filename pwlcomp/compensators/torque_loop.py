"""The rival compensator ``"torque_loop"``: is the network worth it?

It sits where the NN compensator sits (between the PI output ``T_des`` and the
actuator) and, like it, uses the measured actuator output ``T``. Its equation
is the kernel below (one place), called by its block, the fused backend and
the digital controller.

``"torque_loop"``, integral action on the torque error::

    u̇ = K_T (T_c - T) + (dT_des/dt) / m₀,      T_c = clip(T_des, T_lo, T_hi)

``dT_des/dt`` is the derivative filter's output rescaled to a unit-slope
derivative (``pole/gain`` times it). With the actuator on a segment of slope
``m`` the torque error obeys ``d(T_c - T)/dt = -K_T m (T_c - T) + (1 - m/m₀)
dT_des/dt``: a first-order inner loop of bandwidth ``K_T m`` whose feed-forward
is exact where ``m = m₀``. The rule (:func:`torque_loop_gain`): ``K_T m_min =
bandwidth_factor · B/M``, an inner loop that factor faster than the plant on
the flattest segment. It assumes the actuator is static and increasing, and
knows nothing else of it.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jitable
from ..blocks.filter import inverse_rate_scale
from ..params.paper import PaperConfig, sampling_of
from .base import Compensator
from .common import _positive_slopes
from .inner_loop import gain_budget

__all__ = ["torque_loop_rate", "torque_loop_gain", "nominal_slope", "torque_loop_compensator",
           "torque_loop_update", "TorqueLoop", "TORQUE_LOOP"]


# --------------------------------------------------------------------------
# torque loop
# --------------------------------------------------------------------------
@jitable
def torque_loop_rate(T_des, dT_des_rate, T, K_T, m0, T_lo, T_hi):
    """``u̇ = K_T (clip(T_des) - T) + dT_des_rate / m₀`` (``dT_des_rate``: ``dT_des/dt``).

    Parameters
    ----------
    T_des : float
        The PI output; clipped to ``[T_lo, T_hi]`` into ``T_c``.
    dT_des_rate : float
        ``dT_des/dt``: the derivative filter's output times ``pole / gain``
        (:func:`~pwlcomp.blocks.filter.inverse_rate_scale`).
    T : float
        The measured actuator output.
    K_T : float
        The integral gain on the torque error (:func:`torque_loop_gain`).
    m0 : float
        The nominal slope of the feed-forward (:func:`nominal_slope`).
    T_lo, T_hi : float
        The actuator's output range (``±inf`` when unbounded).

    Returns
    -------
    float
        ``u̇ = K_T (T_c - T) + dT_des_rate / m0``.

    Examples
    --------
    >>> torque_loop_rate(2.0, 0.3, 0.5, 10.0, 1.5, -1.0, 1.0)    # T_c = 1: 10·0.5 + 0.3/1.5
    5.2
    """
    T_c = min(max(T_des, T_lo), T_hi)
    return K_T * (T_c - T) + dT_des_rate / m0


def nominal_slope(config: PaperConfig) -> float:
    """``m₀`` of the torque loop: configured, or ``sqrt(m_min m_max)`` of the positive slopes.

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    float
    """
    p = config.torque_loop
    if p.nominal_slope is not None:
        return p.nominal_slope
    s = _positive_slopes(config.actuator)
    return math.sqrt(min(s) * max(s))


def torque_loop_gain(config: PaperConfig) -> float:
    """``K_T``: configured, or ``bandwidth_factor · (B/M) / m_min`` (the module's rule).

    ``m_min`` is the actuator model's smallest positive slope and ``B`` includes
    the viscous friction. (The paper's loop: 20 · 63.4 / 0.5 = 2536 s⁻¹.) In a
    sampled loop it is capped so that the delayed inner loop's gain per sample
    ``K_T m_max Ts`` stays at 0.7 of critical, the rule of
    :func:`pwlcomp.compensators.design.design_for_sampling` (350 s⁻¹ at 1 ms, delay 1);
    with a torque observer, by the same margin rule as the NN's gain
    (:func:`~pwlcomp.compensators.inner_loop.gain_budget`: 246 s⁻¹ at τ = 2 ms).

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    float

    Examples
    --------
    >>> round(torque_loop_gain(PaperConfig()))
    2536
    """
    p = config.torque_loop
    if p.gain is not None:
        K_T = p.gain
    else:
        B = config.plant.B + (config.plant.friction.viscous if config.plant.friction else 0.0)
        rate = max(B, 1e-3 * config.plant.M) / config.plant.M   # (B = 0: a slow reference)
        K_T = p.bandwidth_factor * rate / min(_positive_slopes(config.actuator))
    s = config.sampling
    if s is not None:  # the delayed inner loop's gain per sample, as design_for_sampling
        K_T = min(K_T, gain_budget(max(_positive_slopes(config.actuator)), s.delay, s.Ts,
                                   tau=s.observer_tau))
    return K_T


# --------------------------------------------------------------------------
# the blocks
# --------------------------------------------------------------------------
def torque_loop_compensator(config: PaperConfig, name: str = "torque_loop"):
    """The torque loop as a ``control.NonlinearIOSystem`` (continuous time).

    ::

        T_des ──▶┌──────────────────────────────┐
        dT_des ─▶│ u̇ = K_T (T_c - T) + Ṫ_des/m₀ │──▶ u
        T ──────▶└──────────────────────────────┘

    Parameters
    ----------
    config : PaperConfig
        Its ``torque_loop`` settings, actuator model (``m₀``, ``K_T``'s rule
        and the output range) and derivative filter (``dT_des`` is rescaled
        to ``dT_des/dt`` by ``pole/gain``).
    name : str
        Block name (its state is ``<name>_u`` in an interconnection).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``T_des, dT_des, T``; output ``u``; state ``u``.
    """
    import control as ct  # noqa: PLC0415 - blocks only

    K_T, m0 = torque_loop_gain(config), nominal_slope(config)
    scale = inverse_rate_scale(config.filter)
    lo, hi = config.actuator.output_range

    def updfcn(t, x, u, params):
        return np.array([torque_loop_rate(u[0], scale * u[1], u[2], K_T, m0, lo, hi)])

    def outfcn(t, x, u, params):
        return np.array([x[0]])

    sys = ct.NonlinearIOSystem(updfcn, outfcn, inputs=["T_des", "dT_des", "T"], outputs=["u"],
                               states=["u"], name=name)
    sys.x0 = np.zeros(1)
    return sys


@jitable
def torque_loop_update(u, T_des, dT_des_rate, T, Ts, K_T, m0, T_lo, T_hi):
    """The torque loop's step: forward Euler of :func:`torque_loop_rate`.

    Parameters
    ----------
    u : float
        The torque loop's state, its command, at this sample.
    T_des : float
        The PI output at this sample.
    dT_des_rate : float
        ``dT_des/dt``: the derivative filter's output times ``pole / gain``.
    T : float
        The measured actuator output (held over the previous interval).
    Ts : float
        Sample time (s).
    K_T, m0, T_lo, T_hi : float
        As for :func:`torque_loop_rate`.

    Returns
    -------
    float
        The command ``u`` at the next sample.

    Examples
    --------
    >>> round(torque_loop_update(0.0, 2.0, 0.3, 0.5, 1e-3, 10.0, 1.5, -1.0, 1.0), 12)
    0.0052
    """
    return u + Ts * torque_loop_rate(T_des, dT_des_rate, T, K_T, m0, T_lo, T_hi)


class TorqueLoop(Compensator):
    """The rival torque loop, mode ``"torque_loop"`` (block ``torque_loop``).

    Continuous: :func:`torque_loop_compensator`. Sampled: forward Euler of
    its rate (:func:`torque_loop_update`), ``K_T`` capped by the sampled inner
    loop's rule (:func:`torque_loop_gain`).
    """

    mode = "torque_loop"
    block_name = "torque_loop"

    def state_names(self, config, sampled=False):
        return ["u"]

    def block(self, config, model):
        return torque_loop_compensator(config, name=self.block_name)

    def discrete_block(self, config, model, measured_T="T_m"):
        import control as ct  # noqa: PLC0415 - blocks only

        Ts = sampling_of(config).Ts
        p = self.compiled_params(config, model)
        K_T, m0 = p["K_T"], p["m0"]
        scale = inverse_rate_scale(config.filter)
        lo, hi = config.actuator.output_range

        def step(x, u):
            nxt = torque_loop_update(x[0], u[0], scale * u[1], u[2], Ts, K_T, m0, lo, hi)
            return np.array([nxt]), nxt

        sys = ct.nlsys(lambda t, x, u, params: step(x, u)[0],
                       lambda t, x, u, params: np.array([step(x, u)[1]]),
                       inputs=["T_des", "dT_des", measured_T], outputs=["u"],
                       states=self.state_names(config, True), name=self.block_name, dt=Ts)
        sys.x0 = self.initial_state(config, True)
        return sys

    def compiled_params(self, config, model):
        return {"K_T": torque_loop_gain(config), "m0": nominal_slope(config)}


#: the torque loop (:class:`TorqueLoop`)
TORQUE_LOOP = TorqueLoop()
