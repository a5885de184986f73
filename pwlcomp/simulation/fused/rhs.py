"""The fused backend's compiled loop: its right-hand side, Jacobian columns, outputs.

:func:`_rhs_into` *composes the very kernels the blocks call*
(:func:`~pwlcomp.nonlinearity.kernels.actuator_output` for the actuator maps and the
backlash, :func:`~pwlcomp.nonlinearity.kernels.inverse_output`,
:func:`~pwlcomp.blocks.servo.plant_accel`, :func:`~pwlcomp.blocks.pi.pi_output`,
:func:`~pwlcomp.blocks.filter.filter_output`, :func:`~pwlcomp.compensators.nn.nn_derivatives_into`,
:func:`~pwlcomp.blocks.filter.filter_rate`, :func:`~pwlcomp.blocks.pi.feedforward_torque`,
:func:`~pwlcomp.signals.references.reference_kernel`, the rivals' rates): this module only
wires them, so there is no second copy of an equation. One compiled function
serves every mode and actuator: integer flags (:data:`IP`) select the wiring.
:mod:`pwlcomp.simulation.fused.continuous` packs the parameters and drives the integration
(:mod:`pwlcomp.simulation.fused.bdf`).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ..._jit import HAVE_NUMBA, njit_free
from ...blocks.filter import filter_output, filter_rate
from ...blocks.pi import feedforward_torque, pi_output
from ...blocks.servo import plant_accel
from ...compensators.adaptive_inverse import adaptive_inverse_output, adaptive_rates_into
from ...compensators.nn import nn_derivatives_into, nn_state_size
from ...compensators.torque_loop import torque_loop_rate
from ...loops.modes import ADAPTIVE, INVERSE, NN, TORQUE_LOOP
from ...nonlinearity.kernels import actuator_output, actuator_rate, inverse_output
from ...signals.faults import noise_join, noise_point
from ...signals.references import reference_kernel

# error_model="numpy": a division by zero gives inf or NaN (which the integrator
# treats as a failed step) instead of raising ZeroDivisionError from compiled code
if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency; without it this runs as numpy

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func


__all__ = ["IP", "FP", "N_EXT", "EXTERNAL"]

#: reference code meaning "w_d, dw_d are passed in by the Python wrapper"
EXTERNAL = -1
#: the Python-evaluated signals ``ext = [w_d, dw_d, T_d, n_w, n_T]``
N_EXT = 5

#: the int64 entries of FusedLoop.ip, by name: flags, then state indices (-1: absent;
#: ``comp`` is the compensator's first state)
IP = IntEnum("IP", ["mode", "ref", "act_kind", "act_memory", "inv_kind", "L", "feedforward",
                    "w", "xi", "z", "comp", "m", "n_theta", "noise"], start=0)
#: the float64 entries of FusedLoop.fp, by name: the plant, the plant model of f̂,
#: PI, filter, the time of an actuator change and the inverse's rate scale
FP = IntEnum("FP", ["M", "B", "fc", "fv", "vs", "M_hat", "B_hat", "fc_hat", "fv_hat", "vs_hat",
                    "Kp", "Ki", "robust_gain", "delta", "pole", "gain", "t_change",
                    "inv_scale", "K_T", "m0", "gamma", "m_lo", "m_hi", "T_lo", "T_hi",
                    "noise_dt", "noise_w_std", "noise_T_std"],
            start=0)

_SQRT_EPS = math.sqrt(np.finfo(float).eps)



# --------------------------------------------------------------------------
# compiled wiring (numba); every equation is a kernel from another module
# --------------------------------------------------------------------------
@njit_free(cache=True, error_model="numpy")
def _signals(t_sig, x, ext, p):
    """``(w, w_d, dw_d, e, T_des, dT_des, u, T)``: the connections of closed_loop.

    ``t_sig`` is the time at which the piecewise signals (reference, actuator
    change) are read; ``ext`` the Python-evaluated ones.
    """
    ip, fp = p.ip, p.fp
    mode = ip[IP.mode]
    w = x[ip[IP.w]]
    if ip[IP.ref] == EXTERNAL:
        w_d, dw_d = ext[0], ext[1]
    else:
        w_d, dw_d = reference_kernel(ip[IP.ref], p.rp, t_sig)
    n_w = ext[3] + _noise(t_sig, p, 0)
    e = w_d - (w + n_w)                        # error junction on w_m = w + n_w
    T_des = pi_output(x[ip[IP.xi]], e, fp[FP.Kp], fp[FP.Ki], fp[FP.robust_gain],
                      fp[FP.delta])
    if ip[IP.feedforward] == 1:
        T_des += feedforward_torque(w_d, dw_d, fp[FP.M_hat], fp[FP.B_hat], fp[FP.fc_hat],
                                    fp[FP.fv_hat], fp[FP.vs_hat])
    dT_des = 0.0
    if ip[IP.z] >= 0:                          # the derivative filter is in the loop
        dT_des = filter_output(x[ip[IP.z]], T_des, fp[FP.pole], fp[FP.gain])
    if mode == NN:
        u = x[ip[IP.comp]]                       # u = u_hat
    elif mode == TORQUE_LOOP:
        u = x[ip[IP.comp]]
    elif mode == ADAPTIVE:
        a = ip[IP.comp]
        u = adaptive_inverse_output(min(max(T_des, fp[FP.T_lo]), fp[FP.T_hi]),
                                    x[a:a + ip[IP.n_theta]], p.knots, fp[FP.m_lo], fp[FP.m_hi])
    elif mode == INVERSE:
        u = inverse_output(ip[IP.inv_kind], T_des, fp[FP.inv_scale] * dT_des, p.inv_knots,
                           p.inv_values, p.inv_slopes, p.inv_params)
    else:                                      # the actuator is fed by T_des
        u = T_des
    T = _actuator(t_sig, x, u, p, False)
    return w, w_d, dw_d, e, T_des, dT_des, u, T


@njit_free(cache=True, error_model="numpy")
def _noise(t, p, which):
    """Sensor noise ``n_w`` (``which = 0``) or ``n_T`` (1) at ``t``: MeasurementNoise.__call__."""
    if p.ip[IP.noise] == 0:
        return 0.0
    fp = p.fp
    k, frac = noise_point(t, fp[FP.noise_dt])
    z = noise_join(p.noise[which, k], p.noise[which, k + 1], frac)
    return (fp[FP.noise_w_std] if which == 0 else fp[FP.noise_T_std]) * z


@njit_free(cache=True, error_model="numpy")
def _actuator(t_sig, x, u, p, rate):
    """The actuator's output ``T`` (``rate=False``) or its memory's ``dm/dt`` (``True``),
    from its kernel before or after an ActuatorChange."""
    ip = p.ip
    m = x[ip[IP.m]] if ip[IP.act_memory] == 1 else 0.0
    if t_sig >= p.fp[FP.t_change]:
        knots, values, slopes, params = p.act2_knots, p.act2_values, p.act2_slopes, p.act2_params
    else:
        knots, values, slopes, params = p.act_knots, p.act_values, p.act_slopes, p.act_params
    if rate:
        return actuator_rate(ip[IP.act_kind], m, u, knots, values, slopes, params)
    return actuator_output(ip[IP.act_kind], m, u, knots, values, slopes, params)


@njit_free(cache=True, error_model="numpy")
def _rhs_into(t, x, ext, t_hi, p, dx):
    """``dx/dt`` written into ``dx`` (no allocation); piecewise signals are read at
    ``min(t, t_hi)`` (left value at an edge).

    Compiled without numba's reference counting, like every function the compiled BDF
    calls each step: it returns nothing (an array returned to a caller that counts
    references would be released once too often)."""
    ip, fp = p.ip, p.fp
    t_sig = min(t, t_hi)
    w, w_d, dw_d, e, T_des, dT_des, u, T = _signals(t_sig, x, ext, p)
    T_m = T + ext[4] + _noise(t_sig, p, 1)     # the compensators measure T + n_T
    for i in range(dx.shape[0]):
        dx[i] = 0.0
    dx[ip[IP.w]] = plant_accel(w, T, ext[2], fp[FP.M], fp[FP.B], fp[FP.fc], fp[FP.fv],
                               fp[FP.vs])
    dx[ip[IP.xi]] = e                          # PI integrator: xi' = e
    iz = ip[IP.z]
    if iz >= 0:                                # derivative filter state
        dx[iz] = filter_rate(x[iz], T_des, fp[FP.pole])
    if ip[IP.mode] == NN:
        L = ip[IP.L]
        a = ip[IP.comp]
        b = a + nn_state_size(L)
        nn_derivatives_into(dx[a:b], x[a:b], e, w_d, T_des, dT_des, T_m, L, p.gains)
    elif ip[IP.mode] == TORQUE_LOOP:
        dx[ip[IP.comp]] = torque_loop_rate(T_des, fp[FP.inv_scale] * dT_des, T_m,
                                            fp[FP.K_T], fp[FP.m0], fp[FP.T_lo], fp[FP.T_hi])
    elif ip[IP.mode] == ADAPTIVE:
        a = ip[IP.comp]
        n = ip[IP.n_theta]
        b = a + n + n * n
        adaptive_rates_into(dx[a:b], x[a:b], u, T_m, p.knots, fp[FP.gamma],
                            fp[FP.m_lo], fp[FP.m_hi])
    if ip[IP.act_memory] == 1:
        dx[ip[IP.m]] = _actuator(t_sig, x, u, p, True)


@njit(cache=True, error_model="numpy")
def _rhs(t, x, ext, t_hi, p):
    """``dx/dt`` (:func:`_rhs_into` into a new array)."""
    dx = np.empty(x.shape[0])
    _rhs_into(t, x, ext, t_hi, p, dx)
    return dx


@njit_free(cache=True, error_model="numpy")
def _jac_columns(t, x, ext, t_hi, p, f0, JT, xp, f1, skip_lo, skip_hi):
    """Forward differences of :func:`_rhs_into`: ``JT[j]`` is the Jacobian's column j,
    for every ``j`` outside ``[skip_lo, skip_hi)`` (those columns are left as they are).

    ``f0`` holds ``dx/dt`` at ``x``; ``xp`` and ``f1`` are work arrays. Every
    column costs one evaluation: the loop's Jacobian has no structurally
    orthogonal columns to group (``u_hat``'s rate reads every weight through
    the network's output, and every weight's rate reads every other through
    ``‖Ẑ‖_F``: ``benchmarks/bench_backends.py`` checks the pattern).
    """
    n = x.shape[0]
    for i in range(n):
        xp[i] = x[i]
    for j in range(n):
        if skip_lo <= j < skip_hi:
            continue
        xj = x[j]
        xp[j] = xj + _SQRT_EPS * max(abs(xj), 1.0)
        h = xp[j] - xj                         # the increment actually represented
        _rhs_into(t, xp, ext, t_hi, p, f1)
        for i in range(n):
            JT[j, i] = (f1[i] - f0[i]) / h
        xp[j] = xj


@njit_free(cache=True, error_model="numpy")
def _weight_columns(p):
    """``(lo, hi)``: the state indices of the NN weights V, W (empty if no NN).

    The weights are the slow states: their rates scale with ``|T̃|`` and they
    enter the other rates smoothly, so their Jacobian columns change slowly
    while those of the loop's own states jump at every kink of the actuator
    (:func:`_integrate` refreshes those first).
    """
    if p.ip[IP.mode] != NN:
        return 0, 0
    a = p.ip[IP.comp]
    return a + 1, a + nn_state_size(p.ip[IP.L])


@njit(cache=True, error_model="numpy")
def _jac(t, x, ext, t_hi, p):
    """Forward-difference Jacobian of :func:`_rhs`, all columns in compiled code."""
    n = x.shape[0]
    f0 = _rhs(t, x, ext, t_hi, p)
    JT = np.empty((n, n))
    _jac_columns(t, x, ext, t_hi, p, f0, JT, np.empty(n), np.empty(n), n, n)
    return JT.T.copy()


@njit(cache=True, error_model="numpy")
def _outputs(ts, XT, EXTT, p):
    """The loop outputs ``(w, w_d, e, T_des, u, T)`` at each time, shape (6, N).

    ``XT`` and ``EXTT`` hold one time per row, so that each row is contiguous
    like the state :func:`_rhs` sees (one compiled form of :func:`_signals`).
    """
    Y = np.empty((6, ts.shape[0]))
    for k in range(ts.shape[0]):
        w, w_d, dw_d, e, T_des, dT_des, u, T = _signals(ts[k], XT[k], EXTT[k], p)
        Y[0, k] = w
        Y[1, k] = w_d
        Y[2, k] = e
        Y[3, k] = T_des
        Y[4, k] = u
        Y[5, k] = T
    return Y
