"""Block factories: each returns a named ``control.NonlinearIOSystem``.

The equations live in the small ``*_rhs`` / ``*_output`` kernels below (and in
:mod:`pwlcomp.nonlinearity` / :mod:`pwlcomp.compensators.nn`); the factories only
bind parameters by closure and name the signals. The fused backend calls the
same kernels. Every block carries its initial state as the attribute ``x0``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .._jit import jitable
from ..params.loop import PlantParams
from ._common import _check

__all__ = ["plant", "plant_accel", "friction_torque", "plant_step", "plant_substeps"]


# --------------------------------------------------------------------------
# kernels (pure; shared with the fused backend)
# --------------------------------------------------------------------------
@jitable
def friction_torque(w, coulomb, viscous, vs):
    """``T_f(w) = Fc tanh(w / vs) + Fv w`` (smooth Coulomb + viscous).

    Parameters
    ----------
    w : float
        Velocity.
    coulomb, viscous, vs : float
        ``Fc``, ``Fv`` and the velocity scale of :class:`~pwlcomp.Friction`.

    Returns
    -------
    float
        The friction torque.
    """
    return coulomb * np.tanh(w / vs) + viscous * w


@jitable
def plant_accel(w, T, T_d, M, B, coulomb, viscous, vs):
    """``dw/dt`` from ``M dw/dt + B w + T_f(w) + T_d = T`` (Eq. 7).

    Parameters
    ----------
    w : float
        Velocity (the plant's state).
    T : float
        Actuator torque.
    T_d : float
        Load disturbance.
    M, B : float
        Inertia and damping (:class:`~pwlcomp.PlantParams`).
    coulomb, viscous, vs : float
        Friction parameters, as for :func:`friction_torque` (zeros and 1 for
        no friction).

    Returns
    -------
    float
        ``(T - B w - T_f(w) - T_d) / M``.
    """
    return (T - B * w - friction_torque(w, coulomb, viscous, vs) - T_d) / M


def _friction_args(p: PlantParams) -> tuple[float, float, float]:
    f = p.friction
    return (0.0, 0.0, 1.0) if f is None else (f.coulomb, f.viscous, f.velocity_scale)


# --------------------------------------------------------------------------
# factories
# --------------------------------------------------------------------------
def plant(params: PlantParams | None = None, name: str = "plant"):
    """Velocity servo ``M ẇ + B w + T_f(w) + T_d = T``.

    ::

        T ───▶┌────────┐
              │ plant  │──▶ w (= θ̇)
        T_d ─▶└────────┘

    Parameters
    ----------
    params : PlantParams, optional
        ``M``, ``B`` and the friction model; the paper's values by default.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``T, T_d``; output ``w``; state ``w``.

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`~pwlcomp.PlantParams`.

    Examples
    --------
    >>> sys = plant()
    >>> float(sys.dynamics(0, [0.0], [0.951, 0.0])[0])   # (T - B w)/M, w = 0
    63.4
    """
    p = _check(params, PlantParams, "params")
    M, B = p.M, p.B
    fc, fv, vs = _friction_args(p)

    def updfcn(t, x, u, params):
        return np.array([plant_accel(x[0], u[0], u[1], M, B, fc, fv, vs)])

    def outfcn(t, x, u, params):
        return np.array([x[0]])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=["T", "T_d"], outputs=["w"], states=["w"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


@jitable
def plant_substeps(Ts, M, B, fc, fv, vs):
    """RK4 sub-steps per sample for Coulomb friction (0: the exact step applies).

    Enough that each sub-step spans at most 1 % of the plant's fastest time
    constant ``M / (B + F_v + F_c / v_s)`` (the friction's slope at ``w = 0``
    is its steepest): one sample's error is then below 1e-10 even where the
    smooth Coulomb term bends hardest (5 % left 9e-9, tested).

    Parameters
    ----------
    Ts : float
        Sample time (s).
    M, B : float
        Inertia and damping (:class:`~pwlcomp.PlantParams`).
    fc, fv, vs : float
        Coulomb and viscous friction and the Coulomb term's velocity scale
        (:class:`~pwlcomp.Friction`; ``0, 0, 1`` without friction).

    Returns
    -------
    int
        ``0`` when ``fc == 0``, else ``max(1, ceil(100 Ts (B + fv + fc / vs)
        / M))``.

    Examples
    --------
    >>> plant_substeps(1e-3, 0.015, 0.951, 0.0, 0.0, 1.0)     # no Coulomb friction
    0
    >>> plant_substeps(1e-3, 0.015, 0.951, 0.1, 0.0, 0.01)    # rate 730 1/s
    74
    """
    if fc == 0.0:
        return 0
    rate = (B + fv + fc / vs) / M
    return max(1, int(math.ceil(Ts * rate / 0.01)))


@jitable
def plant_step(w, T, T_d, M, B, fc, fv, vs, Ts, n_sub):
    """``w`` one sample later, ``T`` and ``T_d`` held over the interval.

    ``n_sub == 0`` (no Coulomb friction): the exact zero-order-hold step of
    ``M ẇ + (B + F_v) w = T - T_d``, ``w+ = a w + (1 - a)(T - T_d)/(B + F_v)``
    with ``a = exp(-(B + F_v) Ts / M)`` (``w + Ts (T - T_d)/M`` without
    damping). Otherwise ``n_sub`` classical RK4 steps of
    :func:`~pwlcomp.blocks.servo.plant_accel`.

    Parameters
    ----------
    w : float
        Velocity at this sample (rad/s).
    T : float
        Actuator output, held over the interval.
    T_d : float
        Load disturbance, held over the interval.
    M, B : float
        Inertia and damping (:class:`~pwlcomp.PlantParams`).
    fc, fv, vs : float
        Coulomb and viscous friction and the Coulomb term's velocity scale
        (:class:`~pwlcomp.Friction`; ``0, 0, 1`` without friction).
    Ts : float
        Sample time (s).
    n_sub : int
        RK4 sub-steps, from :func:`plant_substeps` (0: the exact step, which
        ignores ``fc``).

    Returns
    -------
    float
        The velocity one sample later.

    Examples
    --------
    One millisecond from rest under ``T = 1``, exactly and by 4 RK4 steps:

    >>> w = plant_step(0.0, 1.0, 0.0, 0.015, 0.951, 0.0, 0.0, 1.0, 1e-3, 0)
    >>> w_rk4 = plant_step(0.0, 1.0, 0.0, 0.015, 0.951, 0.0, 0.0, 1.0, 1e-3, 4)
    >>> round(w, 9), bool(abs(w - w_rk4) < 1e-9)
    (0.064597296, True)
    """
    if n_sub == 0:
        Bv = B + fv
        if Bv > 0.0:
            a = math.exp(-Bv * Ts / M)
            return a * w + (1.0 - a) * (T - T_d) / Bv
        return w + Ts * (T - T_d) / M
    h = Ts / n_sub
    for _ in range(n_sub):
        k1 = plant_accel(w, T, T_d, M, B, fc, fv, vs)
        k2 = plant_accel(w + 0.5 * h * k1, T, T_d, M, B, fc, fv, vs)
        k3 = plant_accel(w + 0.5 * h * k2, T, T_d, M, B, fc, fv, vs)
        k4 = plant_accel(w + h * k3, T, T_d, M, B, fc, fv, vs)
        w = w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return w
