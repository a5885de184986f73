"""The PI law of Eq. (10), with v1 of Eq. (11) and f̂ of Eq. (9): kernels, step and block."""

from __future__ import annotations

import control as ct
import numpy as np

from .._jit import jitable
from ..params.loop import PIParams, PlantParams
from ._common import _check
from .servo import _friction_args, friction_torque

__all__ = ["pi_output", "feedforward_torque", "pi_controller", "pi_update"]


@jitable
def pi_output(xi, e, Kp, Ki, robust_gain, delta):
    """``T_des = Kp e + Ki xi + robust_gain sgn(e)`` (Eq. 10, v1 of Eq. 11).

    ``xi`` is the integral of ``e``; the sign is ``tanh(e / delta)``
    (exact for ``delta == 0``). The feedforward ``f̂`` is added by the caller.

    Parameters
    ----------
    xi : float
        The integral of ``e`` (the PI block's state).
    e : float
        Tracking error.
    Kp, Ki : float
        PI gains.
    robust_gain : float
        Gain of the sign term (0: none).
    delta : float
        Width of the smooth sign, ``>= 0``.

    Returns
    -------
    float
        ``T_des`` without feedforward.
    """
    out = Kp * e + Ki * xi
    if robust_gain > 0.0:
        if delta > 0.0:
            out += robust_gain * np.tanh(e / delta)
        else:
            out += robust_gain * np.sign(e)
    return out


@jitable
def feedforward_torque(w_d, dw_d, M, B, coulomb, viscous, vs):
    """``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9), from a plant model.

    Parameters
    ----------
    w_d, dw_d : float
        Reference velocity and its derivative.
    M, B : float
        The model's inertia and damping.
    coulomb, viscous, vs : float
        The model's friction, as for :func:`friction_torque`.

    Returns
    -------
    float
        ``f̂``.
    """
    return M * dw_d + B * w_d + friction_torque(w_d, coulomb, viscous, vs)


def pi_controller(
    params: PIParams | None = None,
    plant_model: PlantParams | None = None,
    name: str = "pi",
):
    """PI tracking law ``T_des = Kp e + Ki ∫e [+ f̂] [+ robust_gain sgn(e)]`` (Eqs. 10, 11).

    ::

        e ──────▶┌──────┐
        (w_d) ──▶│  PI  │──▶ T_des
        (dw_d) ─▶└──────┘

    Parameters
    ----------
    params : PIParams, optional
        Gains; with ``feedforward=True`` the block gains the inputs ``w_d``
        and ``dw_d`` and adds ``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9).
    plant_model : PlantParams, optional
        The model behind ``f̂``; required when ``params.feedforward``.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``e`` (and ``w_d, dw_d``); output ``T_des``; state ``xi`` (∫e).

    Raises
    ------
    TypeError
        If ``params`` or ``plant_model`` is of the wrong type.
    ValueError
        If ``params.feedforward`` is set and ``plant_model`` is ``None``.
    """
    p = _check(params, PIParams, "params")
    Kp, Ki, rg, dl = p.Kp, p.Ki, p.robust_gain, p.delta
    inputs = ["e"]
    if p.feedforward:
        model = _check(plant_model, PlantParams, "plant_model", required=True)
        Mh, Bh = model.M, model.B
        fc, fv, vs = _friction_args(model)
        inputs += ["w_d", "dw_d"]

        def outfcn(t, x, u, params):
            fhat = feedforward_torque(u[1], u[2], Mh, Bh, fc, fv, vs)
            return np.array([pi_output(x[0], u[0], Kp, Ki, rg, dl) + fhat])
    else:

        def outfcn(t, x, u, params):
            return np.array([pi_output(x[0], u[0], Kp, Ki, rg, dl)])

    def updfcn(t, x, u, params):
        return np.array([u[0]])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=inputs, outputs=["T_des"], states=["xi"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


@jitable
def pi_update(xi, e, Ts):
    """The PI integrator's step: forward Euler of ``xi' = e``.

    Parameters
    ----------
    xi : float
        The integral of the error at this sample.
    e : float
        The error ``w_d - w_m`` at this sample.
    Ts : float
        Sample time (s).

    Returns
    -------
    float
        ``xi + Ts e``, the integral at the next sample.
    """
    return xi + Ts * e
