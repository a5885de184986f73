"""Block factories: each returns a named ``control.NonlinearIOSystem``.

The equations live in the small ``*_rhs`` / ``*_output`` kernels below (and in
:mod:`pwlcomp.nonlinearity` / :mod:`pwlcomp.compensator`); the factories only
bind parameters by closure and name the signals. The fused backend calls the
same kernels. Every block carries its initial state as the attribute ``x0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import control as ct
import numpy as np

from ._jit import jitable
from .nonlinearity import (
    Backlash,
    Nonlinearity,
    PiecewiseLinear,
    backlash_inverse,
    backlash_output,
    backlash_rate,
    inverse_map,
    pwl_map,
)
from .params import FilterParams, PIParams, PlantParams

__all__ = [
    "plant",
    "pi_controller",
    "derivative_filter",
    "actuator",
    "inverse_actuator",
    "signal_source",
    "plant_accel",
    "friction_torque",
    "pi_output",
    "filter_output",
    "filter_rate",
    "feedforward_torque",
]


# --------------------------------------------------------------------------
# kernels (pure; shared with the fused backend)
# --------------------------------------------------------------------------
@jitable
def friction_torque(w, coulomb, viscous, vs):
    """``T_f(w) = Fc tanh(w / vs) + Fv w`` (smooth Coulomb + viscous)."""
    return coulomb * np.tanh(w / vs) + viscous * w


@jitable
def plant_accel(w, T, T_d, M, B, coulomb, viscous, vs):
    """``dw/dt`` from ``M dw/dt + B w + T_f(w) + T_d = T`` (Eq. 7)."""
    return (T - B * w - friction_torque(w, coulomb, viscous, vs) - T_d) / M


@jitable
def pi_output(xi, e, Kp, Ki, robust_gain, delta):
    """``T_des = Kp e + Ki xi + robust_gain sgn(e)`` (Eq. 10, v1 of Eq. 11).

    ``xi`` is the integral of ``e``; the sign is ``tanh(e / delta)``
    (exact for ``delta == 0``). The feedforward ``f̂`` is added by the caller.
    """
    out = Kp * e + Ki * xi
    if robust_gain > 0.0:
        if delta > 0.0:
            out += robust_gain * np.tanh(e / delta)
        else:
            out += robust_gain * np.sign(e)
    return out


@jitable
def filter_output(z, T_des, pole, gain):
    """Output of ``gain s/(s+pole)`` realised as ``ż = T_des - pole z``."""
    return gain * (T_des - pole * z)


@jitable
def filter_rate(z, T_des, pole):
    """State equation of the derivative filter: ``ż = T_des - pole z``."""
    return T_des - pole * z


@jitable
def feedforward_torque(w_d, dw_d, M, B, coulomb, viscous, vs):
    """``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9), from a plant model."""
    return M * dw_d + B * w_d + friction_torque(w_d, coulomb, viscous, vs)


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


def pi_controller(
    params: PIParams | None = None,
    plant_model: PlantParams | None = None,
    name: str = "pi",
):
    """PI tracking law ``T_des = Kp e + Ki ∫e [+ f̂] [- v1]`` (Eqs. 10, 11).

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


def derivative_filter(params: FilterParams | None = None, name: str = "filter"):
    """``dT_des = gain · s/(s + pole) · T_des``, the paper's ``s/(s+100)``.

    ::

        T_des ──▶┌ gain·s/(s+p) ┐──▶ dT_des

    With ``gain = pole`` the output is a unit-slope derivative below ``pole``
    rad/s; with the paper's literal ``gain = 1`` it is that derivative divided
    by ``pole``.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des``; output ``dT_des``; state ``z``.
    """
    p = _check(params, FilterParams, "params")
    pole, gain = p.pole, p.gain

    def updfcn(t, x, u, params):
        return np.array([filter_rate(x[0], u[0], pole)])

    def outfcn(t, x, u, params):
        return np.array([filter_output(x[0], u[0], pole, gain)])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=["T_des"], outputs=["dT_des"], states=["z"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


def actuator(
    nonlinearity: Nonlinearity | None = None,
    name: str = "actuator",
    input: str = "u",
    change=None,
):
    """The actuator ``T = P(u)`` as a static block.

    ::

        u ──▶┌ P(·) ┐──▶ T

    Parameters
    ----------
    nonlinearity : Nonlinearity, optional
        The actuator model; ``None`` is the ideal actuator ``T = u``.
    name : str
        Block name.
    input : str
        Name of the input signal (``"T_des"`` wires the actuator straight to
        the PI output in an implicit interconnection).
    change : pwlcomp.faults.ActuatorChange, optional
        From ``change.time`` on, the actuator is ``change.actuator``.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``u``; output ``T``.

    Examples
    --------
    >>> sys = actuator(PiecewiseLinear.from_paper())
    >>> float(sys.output(0, [], [1.0])[0])
    1.3
    """
    nl = PiecewiseLinear((), (1.0,)) if nonlinearity is None else nonlinearity
    if not isinstance(nl, Nonlinearity):
        raise TypeError(f"nonlinearity must be a Nonlinearity or None, got {nl!r}")
    if change is not None:
        change.check_compatible(nl)
    if isinstance(nl, Backlash):
        return _backlash_block(nl, input, name, change)
    knots, values, slopes = nl.kernel_arrays()
    if change is None:

        def outfcn(t, x, u, params):
            return np.array([pwl_map(u[0], knots, values, slopes)])
    else:
        t_f = change.time
        k2, v2, s2 = change.actuator.kernel_arrays()

        def outfcn(t, x, u, params):
            if t >= t_f:
                return np.array([pwl_map(u[0], k2, v2, s2)])
            return np.array([pwl_map(u[0], knots, values, slopes)])

    sys = ct.NonlinearIOSystem(None, outfcn, inputs=[input], outputs=["T"], name=name)
    sys.x0 = np.zeros(0)
    return sys


def _backlash_block(nl: Backlash, input: str, name: str, change=None):
    """Backlash: state ``m`` (the memory), output ``T = clamp(m, band(u))``."""
    before = nl.kernel_params()
    after = before if change is None else change.actuator.kernel_params()
    t_f = math.inf if change is None else change.time

    def updfcn(t, x, u, params):
        hw, slope, tau = after if t >= t_f else before
        return np.array([backlash_rate(x[0], u[0], hw, slope, tau)])

    def outfcn(t, x, u, params):
        hw, slope, _ = after if t >= t_f else before
        return np.array([backlash_output(x[0], u[0], hw, slope)])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=[input], outputs=["T"], states=["m"], name=name
    )
    sys.x0 = np.array([nl.initial_output])
    return sys


#: width of the smooth sign of the backlash inverse, in units of dT_des/dt
BACKLASH_INVERSE_DELTA = 1e-3


def inverse_actuator(
    model: Nonlinearity, name: str = "inverse", filter: FilterParams | None = None
):
    """A fixed inverse ``u = P̂⁻¹(T_des)`` of an assumed actuator model.

    For a static model this is its (right-)inverse map. For ``Backlash`` it is
    the standard right-inverse ``u = T_des/m + (width/2) sgn(dT_des/dt)``: the
    block then also takes ``dT_des`` from the derivative filter, whose
    ``FilterParams`` (``filter``) rescale it to a unit-slope derivative.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des`` (and ``dT_des`` for backlash); output ``u``.
    """
    if not isinstance(model, Nonlinearity):
        raise TypeError(f"model must be a Nonlinearity, got {model!r}")
    if isinstance(model, Backlash):
        fp = _check(filter, FilterParams, "filter")
        hw, slope, _ = model.kernel_params()
        scale = fp.pole / fp.gain  # dT_des * pole/gain ≈ dT_des/dt
        delta = BACKLASH_INVERSE_DELTA

        def bl_out(t, x, u, params):
            return np.array([backlash_inverse(u[0], scale * u[1], hw, slope, delta)])

        sys = ct.NonlinearIOSystem(None, bl_out, inputs=["T_des", "dT_des"], outputs=["u"],
                                   name=name)
        sys.x0 = np.zeros(0)
        return sys
    if model.nstates:
        raise ValueError(
            f"{type(model).__name__} has memory: its inverse is not a static map"
        )
    knots, values, slopes, gap_lo, gap_hi = model.inverse_kernel()

    def outfcn(t, x, u, params):
        return np.array([inverse_map(u[0], knots, values, slopes, gap_lo, gap_hi)])

    sys = ct.NonlinearIOSystem(None, outfcn, inputs=["T_des"], outputs=["u"], name=name)
    sys.x0 = np.zeros(0)
    return sys


def signal_source(
    func: Callable[[float], Sequence[float]], outputs: Sequence[str], name: str
):
    """A block with no input whose outputs are ``func(t)`` (references, disturbances).

    Evaluating a signal inside the loop keeps its edges sharp: the solver sees
    the true discontinuity instead of a linear interpolation between samples.
    """
    outputs = list(outputs)

    def outfcn(t, x, u, params):
        return np.asarray(func(t), dtype=float).reshape(len(outputs))

    sys = ct.NonlinearIOSystem(None, outfcn, inputs=0, outputs=outputs, name=name)
    sys.x0 = np.zeros(0)
    return sys


def _check(value, kind, name, required=False):
    if value is None:
        if required:
            raise ValueError(f"{name} is required here, got None")
        return kind()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    return value
