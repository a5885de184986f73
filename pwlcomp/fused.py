"""The ``"fused"`` backend: the whole closed loop as one compiled right-hand side.

The block diagram of :func:`pwlcomp.closed_loop` costs python-control a
Python call per block and per signal at every evaluation, and LSODA evaluates
the 61-state nn loop some 25 000 times per 20 s (nine in ten of them for its
finite-difference Jacobian). Here the same loop is one numba function that
*composes the very kernels the blocks call*
(:func:`~pwlcomp.actuator_kernels.actuator_output` for the actuator maps and the
backlash, :func:`~pwlcomp.actuator_kernels.inverse_output`,
:func:`~pwlcomp.blocks.plant_accel`, :func:`~pwlcomp.blocks.pi_output`,
:func:`~pwlcomp.blocks.filter_output`, :func:`~pwlcomp.compensator.nn_derivatives_into`,
:func:`~pwlcomp.blocks.filter_rate`, :func:`~pwlcomp.blocks.feedforward_torque`,
:func:`~pwlcomp.references.reference_kernel`): this module only wires them, so
there is no second copy of an equation.

::

    ext = [w_d, dw_d, T_d, 0, 0] ──┐   (Python: callables, disturbance)
    x ──▶ _signals ──▶ (w, w_d, dw_d, e, T_des, dT_des, u, T)
              │                      │
              └──▶ _rhs = dx/dt ◀────┘ ──▶ _jac (finite differences, compiled)

* One compiled function serves every mode and actuator: integer flags select
  the wiring, so there is one compilation (10 to 20 s on a shared 2-core
  machine, once: ``cache=True`` stores it on disk and later processes load it
  in about 0.3 s). numba's cache only watches this file, so a hash of the
  kernel modules is kept next to it and a change there drops the cache
  (:func:`_check_cache`): an edited kernel can never run stale here.
* The built-in references are evaluated inside the compiled code; a Python
  callable reference or a disturbance is evaluated by a thin
  Python wrapper that passes ``ext`` in.
* The run is integrated piecewise between the ``breaks()`` of the reference,
  the disturbance and an actuator change, each signal held at its left value
  up to an edge, so a square wave's edges are exact instead of being found by
  step rejection.
* The implicit solvers (LSODA, BDF, Radau) get a Jacobian computed by finite
  differences inside the compiled code: one call instead of the 61 Python calls
  LSODA makes for its own finite-difference columns (half the run time). It
  needs no second, hand-derived version of the equations.
* The state layout, labels, initial state and argument checks come from the
  block diagram itself (``closed_loop`` builds in about 1 ms), and the
  divergence stop, step budget and final checks are :mod:`pwlcomp.solver`'s
  (the run's :class:`~pwlcomp.solver.RunGuard` is passed in), so the two
  backends cannot disagree on them.
* Parameters reach the compiled code by name: :data:`IP` and :data:`FP` list
  the entries of the two parameter arrays once, and :func:`pack` fills them
  by those names, so adding a parameter is one name and one value.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from enum import IntEnum
from pathlib import Path
from typing import NamedTuple

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from . import _jit, actuator_kernels, blocks, compensator, references, rivals
from ._jit import HAVE_NUMBA
from .actuator_kernels import STATIC_MAP, actuator_output, actuator_rate, inverse_output
from .blocks import (
    _friction_args,
    feedforward_torque,
    filter_output,
    filter_rate,
    inverse_rate_scale,
    pi_output,
    plant_accel,
)
from .compensator import nn_derivatives_into, nn_gains, nn_state_size
from .loop import closed_loop
from .nonlinearity import IDEAL, check_inverse_kernel
from .references import compiled_kernel, reference_kernel
from .rivals import (
    adaptive_bounds,
    adaptive_inverse_output,
    adaptive_knots,
    adaptive_rate,
    adaptive_rates_into,
    nominal_slope,
    torque_loop_gain,
    torque_loop_rate,
)
from .solver import (
    DIVERGENCE_LIMIT,
    IMPLICIT_METHODS,
    STEPS_PER_SECOND,
    RunGuard,
    SimulationError,
    check_response,
)

# error_model="numpy": a division by zero gives inf or NaN (which the integrator
# treats as a failed step) instead of raising ZeroDivisionError from compiled code
if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency; without it this runs as numpy

    def njit(**_options):
        return lambda func: func


__all__ = ["simulate_fused", "pack", "FusedLoop", "warm_up", "compiled_cache_is_warm", "IP", "FP"]

LINEAR, PWL, INVERSE, NN, TORQUE_LOOP, ADAPTIVE = 0, 1, 2, 3, 4, 5
_MODE_CODE = {"linear": LINEAR, "pwl": PWL, "inverse": INVERSE, "nn": NN,
              "torque_loop": TORQUE_LOOP, "adaptive_inverse": ADAPTIVE}
#: reference code meaning "w_d, dw_d are passed in by the Python wrapper"
EXTERNAL = -1
#: the Python-evaluated signals ``ext = [w_d, dw_d, T_d, n_w, n_T]``
N_EXT = 5

#: the int64 entries of FusedLoop.ip, by name: flags, then state indices (-1: absent)
IP = IntEnum("IP", ["mode", "ref", "act_kind", "act_memory", "inv_kind", "L", "feedforward",
                    "w", "xi", "z", "nn", "m", "rival", "n_theta", "noise"], start=0)
#: the float64 entries of FusedLoop.fp, by name: the plant, the plant model of f̂,
#: PI, filter, the time of an actuator change and the inverse's rate scale
FP = IntEnum("FP", ["M", "B", "fc", "fv", "vs", "M_hat", "B_hat", "fc_hat", "fv_hat", "vs_hat",
                    "Kp", "Ki", "robust_gain", "delta", "pole", "gain", "t_change",
                    "inv_scale", "K_T", "m0", "gamma", "m_lo", "m_hi", "T_lo", "T_hi",
                    "noise_dt", "noise_w_std", "noise_T_std"],
            start=0)

_SQRT_EPS = math.sqrt(np.finfo(float).eps)


def _by_name(enum, values: dict, dtype) -> np.ndarray:
    """The array whose entry ``enum[name]`` is ``values[name]``; every name once."""
    missing = sorted(set(enum.__members__) ^ set(values))
    if missing:  # pragma: no cover - a programming error in pack()
        raise KeyError(f"{enum.__name__}: names missing or unknown: {missing}")
    out = np.empty(len(enum), dtype=dtype)
    for name, v in values.items():
        out[enum[name]] = v
    return out


class FusedLoop(NamedTuple):
    """Everything the compiled loop reads, as typed arrays (see :func:`pack`)."""

    ip: np.ndarray          #: int64 flags and state indices, by :data:`IP`
    fp: np.ndarray          #: float64 scalar parameters, by :data:`FP`
    rp: np.ndarray          #: reference parameters (reference_kernel's ``rp``)
    act_knots: np.ndarray   #: the actuator's ActuatorKernel (identity for mode linear)
    act_values: np.ndarray
    act_slopes: np.ndarray
    act_params: np.ndarray
    act2_knots: np.ndarray  #: the actuator after an ActuatorChange (else the same)
    act2_values: np.ndarray
    act2_slopes: np.ndarray
    act2_params: np.ndarray
    inv_knots: np.ndarray   #: the fixed inverse's InverseKernel, mode inverse only
    inv_values: np.ndarray
    inv_slopes: np.ndarray
    inv_params: np.ndarray
    gains: np.ndarray       #: nn_gains()
    knots: np.ndarray       #: the adaptive inverse's known breakpoints
    noise: np.ndarray       #: MeasurementNoise.standard_samples (2, K), or (2, 1) unused


# --------------------------------------------------------------------------
# compiled wiring (numba); every equation is a kernel from another module
# --------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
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
        u = x[ip[IP.nn]]                       # u = u_hat
    elif mode == TORQUE_LOOP:
        u = x[ip[IP.rival]]
    elif mode == ADAPTIVE:
        a = ip[IP.rival]
        u = adaptive_inverse_output(min(max(T_des, fp[FP.T_lo]), fp[FP.T_hi]),
                                    x[a:a + ip[IP.n_theta]], p.knots, fp[FP.m_lo], fp[FP.m_hi])
    elif mode == INVERSE:
        u = inverse_output(ip[IP.inv_kind], T_des, fp[FP.inv_scale] * dT_des, p.inv_knots,
                           p.inv_values, p.inv_slopes, p.inv_params)
    else:                                      # the actuator is fed by T_des
        u = T_des
    T = _actuator(t_sig, x, u, p, False)
    return w, w_d, dw_d, e, T_des, dT_des, u, T


@njit(cache=True, error_model="numpy")
def _noise(t, p, which):
    """Sensor noise ``n_w`` (``which = 0``) or ``n_T`` (1) at ``t``: MeasurementNoise.__call__."""
    if p.ip[IP.noise] == 0:
        return 0.0
    fp = p.fp
    s = max(t, 0.0) / fp[FP.noise_dt]
    k = int(math.floor(s))
    frac = s - k
    z = p.noise[which, k] * (1.0 - frac) + p.noise[which, k + 1] * frac
    return (fp[FP.noise_w_std] if which == 0 else fp[FP.noise_T_std]) * z


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _rhs_into(t, x, ext, t_hi, p, dx):
    """``dx/dt`` written into ``dx`` (no allocation); piecewise signals are read at
    ``min(t, t_hi)`` (left value at an edge)."""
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
        a = ip[IP.nn]
        b = a + nn_state_size(L)
        nn_derivatives_into(dx[a:b], x[a:b], e, w_d, T_des, dT_des, T_m, L, p.gains)
    elif ip[IP.mode] == TORQUE_LOOP:
        dx[ip[IP.rival]] = torque_loop_rate(T_des, fp[FP.inv_scale] * dT_des, T_m,
                                            fp[FP.K_T], fp[FP.m0], fp[FP.T_lo], fp[FP.T_hi])
    elif ip[IP.mode] == ADAPTIVE:
        a = ip[IP.rival]
        n = ip[IP.n_theta]
        b = a + n + n * n
        adaptive_rates_into(dx[a:b], x[a:b], u, T_m, p.knots, fp[FP.gamma],
                            fp[FP.m_lo], fp[FP.m_hi])
    if ip[IP.act_memory] == 1:
        dx[ip[IP.m]] = _actuator(t_sig, x, u, p, True)
    return dx


@njit(cache=True, error_model="numpy")
def _rhs(t, x, ext, t_hi, p):
    """``dx/dt`` (:func:`_rhs_into` into a new array)."""
    return _rhs_into(t, x, ext, t_hi, p, np.empty(x.shape[0]))


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _weight_columns(p):
    """``(lo, hi)``: the state indices of the NN weights V, W (empty if no NN).

    The weights are the slow states: their rates scale with ``|T̃|`` and they
    enter the other rates smoothly, so their Jacobian columns change slowly
    while those of the loop's own states jump at every kink of the actuator
    (:func:`_integrate` refreshes those first).
    """
    if p.ip[IP.mode] != NN:
        return 0, 0
    a = p.ip[IP.nn]
    return a + 1, a + nn_state_size(p.ip[IP.L])


@njit(cache=True, error_model="numpy")
def _jac(t, x, ext, t_hi, p):
    """Forward-difference Jacobian of :func:`_rhs`, all columns in compiled code."""
    n = x.shape[0]
    f0 = _rhs(t, x, ext, t_hi, p)
    JT = np.empty((n, n))
    _jac_columns(t, x, ext, t_hi, p, f0, JT, np.empty(n), np.empty(n), n, n)
    return JT.T.copy()


# --------------------------------------------------------------------------
# the compiled integrator: variable-order BDF (NDF) over every segment
# --------------------------------------------------------------------------
#: highest order of the BDF/NDF formulas
_MAX_ORDER = 5
#: Newton iterations per attempt (as scipy's BDF)
_NEWTON_MAXITER = 4
#: the NDF coefficients (Shampine & Reichelt, "The MATLAB ODE suite", 1997),
#: as in scipy.integrate.BDF: kappa, gamma_k = sum 1/j, alpha = (1 - kappa) gamma
_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
_GAMMA = np.concatenate(([0.0], np.cumsum(1.0 / np.arange(1, _MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERROR_CONST = _KAPPA * _GAMMA + 1.0 / np.arange(1, _MAX_ORDER + 2)
#: the LU of the iteration matrix is kept while h/alpha changes by less than this
#: share (LSODA's CCMAX), the correction scaled by 2/(1 + ratio) meanwhile
_LU_KEEP = 0.3
#: step factor after Newton failed with a fresh Jacobian (scipy: 0.5, LSODA: 0.25)
_NEWTON_CUT = 0.5
#: ... and the most the step may grow at its next change (scipy: 10)
_GROW_AFTER_FAIL = 10.0
_EPS = float(np.finfo(float).eps)
#: a Jacobian refreshed after a failed Newton attempt is taken at its last iterate
_JAC_AT_ITERATE = True
#: the weights' Jacobian columns are refreshed once this many steps old (LSODA's MSBP)
_JAC_AGE = 20
#: what _integrate reports in ``info`` (float64 entries, by name)
_INFO = IntEnum("_INFO", ["status", "t", "n_out", "steps", "t_prev", "t_stop", "nfev",
                          "njev", "npjev", "nlu", "nrej", "nfail"], start=0)
#: _integrate's status: finished, a state reached DIVERGENCE_LIMIT, step budget
#: spent, step size underflow (the solver could not go on)
_OK, _DIVERGED, _BUDGET, _FAILED = 0, 1, 2, 3

try:  # LAPACK's dgetrf as numba's own np.linalg binds it (a cacheable external call)
    from numba import types as _nbtypes
    from numba.np.linalg import _LAPACK

    _GETRF = _LAPACK().numba_xxgetrf(_nbtypes.float64)
    _HAVE_GETRF = True
except Exception:  # pragma: no cover - another numba: the plain loops below
    _GETRF = None
    _HAVE_GETRF = False


@njit(cache=True, error_model="numpy")
def _lu_factor(F, ipiv):
    """LU with partial pivoting of the matrix whose transpose ``F`` holds (in place).

    ``F`` is C-ordered, so it is the matrix in Fortran order: LAPACK's dgetrf
    factors it directly; ``ipiv`` gets its 1-based pivots. False if singular.
    """
    n = F.shape[0]
    if _HAVE_GETRF:
        return _GETRF(ord("d"), n, n, F.ctypes, n, ipiv.ctypes) == 0
    A = F.T  # pragma: no cover - the same algorithm, in loops
    for k in range(n):
        q = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[q, k]):
                q = i
        ipiv[k] = q + 1
        if A[q, k] == 0.0:
            return False
        if q != k:
            for j in range(n):
                A[k, j], A[q, j] = A[q, j], A[k, j]
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= A[i, k] * A[k, j]
    return True


@njit(cache=True, error_model="numpy")
def _lu_solve(F, ipiv, b):
    """Solve in place with the factors of :func:`_lu_factor` (``F[j, i]`` is entry (i, j))."""
    n = F.shape[0]
    for k in range(n):
        q = ipiv[k] - 1
        if q != k:
            b[k], b[q] = b[q], b[k]
    for j in range(n):                  # unit lower triangle, by columns
        bj = b[j]
        if bj != 0.0:
            for i in range(j + 1, n):
                b[i] -= F[j, i] * bj
    for j in range(n - 1, -1, -1):      # upper triangle, by columns
        b[j] /= F[j, j]
        bj = b[j]
        for i in range(j):
            b[i] -= F[j, i] * bj


@njit(cache=True, error_model="numpy")
def _max_norm(v, scale):
    """``max |v_i| / scale_i`` (LSODA's weighted max norm); NaN stays NaN."""
    m = 0.0
    for i in range(v.shape[0]):
        r = abs(v[i]) / scale[i]
        if not r <= m:
            m = r
    return m


@njit(cache=True, error_model="numpy")
def _max_abs(v):
    """``max |v_i|``; NaN if any entry is NaN."""
    m = 0.0
    for i in range(v.shape[0]):
        r = abs(v[i])
        if not r <= m:
            m = r
    return m


@njit(cache=True, error_model="numpy")
def _rescale(D, order, factor, R, tmp):
    """Change the step of the difference array ``D`` by ``factor`` (scipy's change_D)."""
    # R = compute_R(order, factor) @ compute_R(order, 1), as scipy.integrate.BDF
    k = order + 1
    U = np.empty((k, k))
    for which in range(2):
        M = R if which == 0 else U
        fac = factor if which == 0 else 1.0
        for j in range(k):
            M[0, j] = 1.0
        for i in range(1, k):
            M[i, 0] = 0.0
            for j in range(1, k):
                M[i, j] = M[i - 1, j] * (i - 1 - fac * j) / i
    RU = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            s = 0.0
            for m in range(k):
                s += R[i, m] * U[m, j]
            RU[i, j] = s
    n = D.shape[1]
    for j in range(k):
        for c in range(n):
            s = 0.0
            for m in range(k):
                s += RU[m, j] * D[m, c]
            tmp[j, c] = s
    for j in range(k):
        for c in range(n):
            D[j, c] = tmp[j, c]


@njit(cache=True, error_model="numpy")
def _initial_step(a, b, x, ext, t_hi, p, rtol, atol, max_step, f, f1, y, scale):
    """scipy's ``select_initial_step`` (RMS norms); leaves ``dx/dt`` at ``(a, x)`` in ``f``."""
    n = x.shape[0]
    _rhs_into(a, x, ext, t_hi, p, f)
    d0 = d1 = 0.0
    for i in range(n):
        scale[i] = atol + rtol * abs(x[i])
        d0 += (x[i] / scale[i]) ** 2
        d1 += (f[i] / scale[i]) ** 2
    d0, d1 = math.sqrt(d0 / n), math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, b - a)
    for i in range(n):
        y[i] = x[i] + h0 * f[i]
    _rhs_into(a + h0, y, ext, t_hi, p, f1)
    d2 = 0.0
    for i in range(n):
        d2 += ((f1[i] - f[i]) / scale[i]) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.5
    return min(100.0 * h0, h1, b - a, max_step)


@njit(cache=True, error_model="numpy")
def _predict(D, order, rtol, atol, y_pred, psi, scale):
    """The predictor ``sum D[:order+1]``, ``psi`` and the error scale at it."""
    for i in range(D.shape[1]):
        s = 0.0
        for k in range(order + 1):
            s += D[k, i]
        y_pred[i] = s
        s = 0.0
        for k in range(1, order + 1):
            s += D[k, i] * _GAMMA[k]
        psi[i] = s / _ALPHA[order]
        scale[i] = atol + rtol * abs(y_pred[i])


@njit(cache=True, error_model="numpy")
def _iteration_matrix(JT, c, F, ipiv):
    """Factor ``I - c J`` (its transpose in ``F``: see :func:`_lu_factor`)."""
    n = JT.shape[0]
    for j in range(n):
        for i in range(n):
            F[j, i] = -c * JT[j, i]
        F[j, j] += 1.0
    return _lu_factor(F, ipiv)


@njit(cache=True, error_model="numpy")
def _newton(t_new, ext, t_hi, p, y_pred, psi, c, corr, F, ipiv, scale, newton_tol, y, d, dy,
            f):
    """scipy's ``solve_bdf_system``: ``(converged, iterations)``; the solution in
    ``y``, its correction from the predictor in ``d``."""
    n = y.shape[0]
    for i in range(n):
        y[i] = y_pred[i]
        d[i] = 0.0
    dy_norm_old = -1.0
    rate = -1.0
    for it in range(_NEWTON_MAXITER):
        _rhs_into(t_new, y, ext, t_hi, p, f)
        finite = True
        for i in range(n):
            if not math.isfinite(f[i]):
                finite = False
            dy[i] = c * f[i] - psi[i] - d[i]
        if not finite:
            return False, it + 1
        _lu_solve(F, ipiv, dy)
        if corr != 1.0:
            for i in range(n):
                dy[i] *= corr
        dy_norm = _max_norm(dy, scale)
        if not dy_norm < np.inf:
            return False, it + 1
        if dy_norm_old >= 0.0:
            rate = dy_norm / dy_norm_old
        if rate >= 0.0 and (rate >= 1.0 or rate ** (_NEWTON_MAXITER - it) / (1.0 - rate)
                            * dy_norm > newton_tol):
            return False, it + 1
        for i in range(n):
            y[i] += dy[i]
            d[i] += dy[i]
        if dy_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dy_norm < newton_tol):
            return True, it + 1
        dy_norm_old = dy_norm
    return False, _NEWTON_MAXITER


@njit(cache=True, error_model="numpy")
def _accept(D, order, d):
    """Update the difference array after a step (``d`` is its newest difference)."""
    n = D.shape[1]
    for i in range(n):
        D[order + 2, i] = d[i] - D[order + 1, i]
        D[order + 1, i] = d[i]
    for k in range(order, -1, -1):
        for i in range(n):
            D[k, i] += D[k + 1, i]


@njit(cache=True, error_model="numpy")
def _dense_output(D, order, t_new, h, t, k_out, k_end, X):
    """The step's interpolant at the samples ``t[k_out:k_end]`` up to ``t_new``;
    returns the next sample's index (scipy's BdfDenseOutput)."""
    n = D.shape[1]
    while k_out < k_end and t[k_out] <= t_new:
        s_k = t[k_out]
        for i in range(n):
            X[i, k_out] = D[0, i]
        prod = 1.0
        for k in range(order):
            prod *= (s_k - (t_new - h * k)) / (h * (1 + k))
            for i in range(n):
                X[i, k_out] += D[k + 1, i] * prod
        k_out += 1
    return k_out


@njit(cache=True, error_model="numpy")
def _next_order(D, order, err, scale, dy):
    """``(order change, step factor before safety)``: scipy's choice between the
    orders ``order - 1``, ``order`` and ``order + 1``."""
    n = D.shape[1]
    em = ep = np.inf
    if order > 1:
        for i in range(n):
            dy[i] = _ERROR_CONST[order - 1] * D[order, i]
        em = _max_norm(dy, scale)
    if order < _MAX_ORDER:
        for i in range(n):
            dy[i] = _ERROR_CONST[order + 1] * D[order + 2, i]
        ep = _max_norm(dy, scale)
    f_m = em ** (-1.0 / order) if em > 0.0 else np.inf
    f_0 = err ** (-1.0 / (order + 1)) if err > 0.0 else np.inf
    f_p = ep ** (-1.0 / (order + 2)) if ep > 0.0 else np.inf
    best, change = f_0, 0
    if f_m > best:
        best, change = f_m, -1
    if f_p > best:
        best, change = f_p, 1
    return change, best


@njit(cache=True, error_model="numpy")
def _integrate(x0, edges, t_his, ext_seg, t, seg_lo, seg_hi, X, p, rtol, atol, max_step,
               max_steps, info):
    """Integrate the loop over every segment ``[edges[k], edges[k+1]]``; fill ``X``.

    A variable-order (1 to 5), quasi-constant step BDF with the NDF
    modification: scipy.integrate.BDF's algorithm (difference array, Newton
    iteration, error estimate, order and step selection), compiled with the
    right-hand side so that no step goes back to Python. Differences from
    scipy's: the error is measured in LSODA's weighted *max* norm (so that the
    one velocity among the 61 states is held to ``rtol`` as LSODA holds it),
    and the LU of ``I - h/alpha J`` is kept while ``h/alpha`` changes by less
    than :data:`_LU_KEEP` (as LSODA does). The Jacobian (forward differences
    of :func:`_rhs_into`) is re-evaluated only when Newton fails to converge
    -- first the columns of the loop's own states, the NN weights' too once
    they are :data:`_JAC_AGE` steps old -- and it is carried across segment
    edges; each segment restarts at order 1.

    Segment ``k`` reads its piecewise signals up to ``t_his[k]`` and its
    Python-evaluated signals from ``ext_seg[k]`` (constant over it); it owns
    the output samples ``seg_lo[k]:seg_hi[k]`` of ``t``. The run guard is
    :class:`~pwlcomp.solver.RunGuard`'s, compiled: a state reaching
    :data:`~pwlcomp.solver.DIVERGENCE_LIMIT` stops it, and so does step
    ``max_steps + 1``. ``info`` gets the outcome (by :data:`_INFO`).
    """
    n = x0.shape[0]
    D = np.zeros((_MAX_ORDER + 3, n))
    R = np.empty((_MAX_ORDER + 1, _MAX_ORDER + 1))
    tmp = np.empty((_MAX_ORDER + 1, n))
    JT = np.empty((n, n))
    F = np.empty((n, n))
    ipiv = np.zeros(n, np.int32)
    x = x0.copy()
    f, f1, y, y_pred = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    psi, d, dy, scale = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    yw = np.empty(n)
    current_jac_failed = False
    newton_tol = max(10.0 * _EPS / rtol, min(0.03, math.sqrt(rtol)))
    safety_num = 0.9 * (2 * _NEWTON_MAXITER + 1)
    nfev = njev = npjev = nlu = nrej = nfail = 0
    steps = 0
    t_prev = t_cur = edges[0]
    refresh = 2                         # 0: keep J, 1: the fast columns, 2: all
    jac_age = 0
    w_lo, w_hi = _weight_columns(p)
    have_lu = False
    c_lu = 1.0
    status = _OK
    n_out = 0
    for seg in range(edges.shape[0] - 1):
        a, b = edges[seg], edges[seg + 1]
        t_hi = t_his[seg]
        ext = ext_seg[seg]
        k_out = seg_lo[seg]
        while k_out < seg_hi[seg] and t[k_out] <= a:
            for i in range(n):
                X[i, k_out] = x[i]
            k_out += 1
        n_out = k_out
        t_cur = a
        if b <= a:
            continue
        # restart at order 1
        h_abs = _initial_step(a, b, x, ext, t_hi, p, rtol, atol, max_step, f, f1, y, scale)
        nfev += 2
        for i in range(n):
            D[0, i] = x[i]
            D[1, i] = f[i] * h_abs
        order = np.int64(1)             # (not a literal: one signature per callee)
        n_equal = 0
        grow_max = 10.0
        current_jac = False
        have_lu = False
        while t_cur < b:
            min_step = 10.0 * (np.nextafter(t_cur, np.inf) - t_cur)
            if h_abs > max_step or h_abs < min_step:
                h_new = max_step if h_abs > max_step else min_step
                _rescale(D, order, h_new / h_abs, R, tmp)
                h_abs = h_new
                n_equal = 0
            err = 0.0
            n_iter = 0
            h = h_abs
            t_new = t_cur
            while True:                         # attempts at one step
                if h_abs < min_step:
                    status = _FAILED
                    break
                t_new = t_cur + h_abs
                if t_new >= b:
                    t_new = b
                    _rescale(D, order, (t_new - t_cur) / h_abs, R, tmp)
                    n_equal = 0
                h = t_new - t_cur
                h_abs = h
                _predict(D, order, rtol, atol, y_pred, psi, scale)
                c = h / _ALPHA[order]
                converged = False
                while True:                     # Newton, with fresher Jacobians
                    if refresh > 0:             # its columns: the fast ones, or all
                        # after a failed Newton attempt, at its last iterate (across
                        # an actuator kink it has the solution's side), else at the
                        # predictor
                        xj = y if current_jac_failed else y_pred
                        _rhs_into(t_new, xj, ext, t_hi, p, f)
                        full = refresh == 2 or w_lo == w_hi
                        skip_lo, skip_hi = (n, n) if full else (w_lo, w_hi)
                        _jac_columns(t_new, xj, ext, t_hi, p, f, JT, yw, f1, skip_lo, skip_hi)
                        nfev += n - (skip_hi - skip_lo) + 1
                        if full:
                            njev += 1
                            jac_age = 0
                        else:
                            npjev += 1
                        refresh = 0
                        current_jac = True
                        current_jac_failed = False
                        have_lu = False
                    if not have_lu or abs(c / c_lu - 1.0) > _LU_KEEP:
                        nlu += 1
                        have_lu = _iteration_matrix(JT, c, F, ipiv)
                        c_lu = c
                        if not have_lu:         # singular: a smaller step
                            break
                    converged, n_iter = _newton(t_new, ext, t_hi, p, y_pred, psi, c,
                                                2.0 / (1.0 + c / c_lu), F, ipiv, scale,
                                                newton_tol, y, d, dy, f)
                    nfev += n_iter
                    if converged or current_jac:
                        break
                    # a fresh Jacobian, then try again: the loop's own columns, and
                    # the weights' too once they are _JAC_AGE accepted steps old
                    refresh = 2 if jac_age >= _JAC_AGE else 1
                    current_jac_failed = _JAC_AT_ITERATE
                if not converged:
                    nrej += 1
                    nfail += 1
                    h_abs *= _NEWTON_CUT
                    _rescale(D, order, _NEWTON_CUT, R, tmp)
                    n_equal = 0
                    grow_max = _GROW_AFTER_FAIL
                    continue
                for i in range(n):
                    scale[i] = atol + rtol * abs(y[i])
                    dy[i] = _ERROR_CONST[order] * d[i]
                err = _max_norm(dy, scale)
                if err <= 1.0:
                    break
                nrej += 1
                factor = 0.2
                if err < np.inf:
                    factor = max(0.2, safety_num / (2 * _NEWTON_MAXITER + n_iter)
                                 * err ** (-1.0 / (order + 1)))
                h_abs *= factor
                _rescale(D, order, factor, R, tmp)
                n_equal = 0
            if status != _OK:
                break
            # an accepted step: the guard first (it sees every accepted step)
            steps += 1
            if steps > max_steps:
                info[_INFO.t_stop] = t_prev + 0.5 * (t_new - t_prev)
                status = _BUDGET
                break
            t_prev = t_new
            _accept(D, order, d)
            k_out = _dense_output(D, order, t_new, h, t, k_out, seg_hi[seg], X)
            n_out = k_out
            t_cur = t_new
            current_jac = False
            jac_age += 1
            if not _max_abs(y) < DIVERGENCE_LIMIT:
                status = _DIVERGED
                break
            n_equal += 1
            if n_equal < order + 1:
                continue
            change, best = _next_order(D, order, err, scale, dy)
            order += change
            factor = min(grow_max, safety_num / (2 * _NEWTON_MAXITER + n_iter) * best)
            grow_max = 10.0
            h_abs *= factor
            _rescale(D, order, factor, R, tmp)
            n_equal = 0
        if status != _OK:
            break
        for i in range(n):
            x[i] = D[0, i]                      # the state at b
    info[_INFO.status] = status
    info[_INFO.t] = t_cur
    info[_INFO.n_out] = n_out
    info[_INFO.steps] = steps
    info[_INFO.t_prev] = t_prev
    info[_INFO.nfev] = nfev
    info[_INFO.njev] = njev
    info[_INFO.npjev] = npjev
    info[_INFO.nlu] = nlu
    info[_INFO.nrej] = nrej
    info[_INFO.nfail] = nfail
    return status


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


# --------------------------------------------------------------------------
# the compiled cache must follow the kernels
# --------------------------------------------------------------------------
_COMPILED = (_signals, _noise, _actuator, _rhs_into, _rhs, _jac_columns, _weight_columns,
             _jac, _lu_factor,
             _lu_solve, _max_norm, _max_abs, _rescale, _initial_step, _predict,
             _iteration_matrix, _newton, _accept, _dense_output, _next_order, _integrate, _outputs)
_cache_checked = False


def _kernel_digest() -> str:
    """A hash of every module whose kernels are compiled into this one."""
    h = hashlib.sha256()
    for mod in (_jit, actuator_kernels, blocks, compensator, references, rivals):
        h.update(Path(mod.__file__).read_bytes())
    if HAVE_NUMBA:
        import numba  # noqa: PLC0415

        h.update(numba.__version__.encode())
    return h.hexdigest()


def _check_cache() -> None:
    """Drop numba's on-disk cache of this module if a kernel module changed.

    numba keys its cache on the source file of the compiled function only; a
    kernel edited in ``compensator.py`` would otherwise keep running in its old
    compiled form here while the blocks backend runs the new one.
    """
    global _cache_checked
    if _cache_checked or not HAVE_NUMBA:
        return
    _cache_checked = True
    caches = [getattr(f, "_cache", None) for f in _COMPILED]
    caches = [c for c in caches if c is not None and hasattr(c, "cache_path")]
    if not caches:  # pragma: no cover - caching disabled
        return
    stamp = Path(caches[0].cache_path) / "pwlcomp_fused_kernels.sha256"
    digest = _kernel_digest()
    try:
        if stamp.exists() and stamp.read_text().strip() == digest:
            return
        for c in caches:
            c.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest + "\n")
    except OSError:  # pragma: no cover - read-only cache: numba recompiles anyway
        pass


_check_cache()  # before anything can load a compiled function from the cache


# --------------------------------------------------------------------------
# Python side
# --------------------------------------------------------------------------
def _farray(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1))


def pack(cfg, mode: str, ref, state_labels, actuator_change=None,
         inverse_model=None, noise=None, t_end: float = 0.0) -> FusedLoop:
    """The typed arrays the compiled loop reads, for ``cfg`` in ``mode``.

    ``state_labels`` are those of ``closed_loop(cfg, mode)``: the state indices
    are looked up by name, so the layout is the block diagram's. Every
    parameter is bound here exactly as ``closed_loop`` binds it, by name
    (:data:`IP`, :data:`FP`).

    Parameters
    ----------
    cfg : PaperConfig
        The configuration.
    mode : str
        The loop (one of :data:`pwlcomp.MODES`).
    ref : Reference
        The reference; a built-in one is compiled in (its checked
        :func:`~pwlcomp.references.compiled_kernel`), any other is evaluated
        in Python.
    state_labels : sequence of str
        The loop's state names.
    actuator_change : ActuatorChange, optional
        A mid-run actuator change.
    inverse_model : Nonlinearity, optional
        The fixed inverse's assumed model (mode inverse); the true actuator
        by default.
    noise : MeasurementNoise, optional
        Sensor noise, evaluated in the compiled code from its samples.
    t_end : float
        The run's end (s): how many noise samples are needed.

    Returns
    -------
    FusedLoop
    """
    labels = list(state_labels)

    def index(name):
        return labels.index(name) if name in labels else -1

    nl = cfg.actuator
    if mode == "linear":                       # closed_loop: actuator(None), T = T_des
        nl, actuator_change = IDEAL, None
    act = nl.kernel()
    act2 = act if actuator_change is None else actuator_change.actuator.kernel()
    model = cfg.actuator if inverse_model is None else inverse_model
    inv = (check_inverse_kernel(model) if mode == "inverse"  # blocks.inverse_actuator(model)
           else act._replace(kind=STATIC_MAP, params=np.zeros(2)))
    kernel = compiled_kernel(ref)
    ref_code, rp = (EXTERNAL, (0.0, 0.0)) if kernel is None else kernel
    rv = _rival_params(cfg, mode)
    ip = _by_name(IP, {
        "mode": _MODE_CODE[mode], "ref": ref_code, "act_kind": act.kind,
        "act_memory": int(nl.nstates > 0), "inv_kind": inv.kind,
        "L": cfg.compensator.hidden, "feedforward": int(cfg.pi.feedforward),
        "w": index("plant_w"), "xi": index("pi_xi"), "z": index("filter_z"),
        "nn": index("nn_u_hat"), "m": index("actuator_m"),
        "rival": max(index("torque_loop_u"), index("adaptive_theta[0]")),
        "n_theta": len(rv["knots"]) + 1, "noise": int(noise is not None),
    }, np.int64)
    fc, fv, vs = _friction_args(cfg.plant)
    pl, pi, fl = cfg.plant, cfg.pi, cfg.filter
    fp = _by_name(FP, {
        "M": pl.M, "B": pl.B, "fc": fc, "fv": fv, "vs": vs,
        # f̂'s model of the plant (closed_loop: pi_controller(cfg.pi, cfg.plant))
        "M_hat": pl.M, "B_hat": pl.B, "fc_hat": fc, "fv_hat": fv, "vs_hat": vs,
        "Kp": pi.Kp, "Ki": pi.Ki, "robust_gain": pi.robust_gain, "delta": pi.delta,
        "pole": fl.pole, "gain": fl.gain,
        "t_change": math.inf if actuator_change is None else float(actuator_change.time),
        "inv_scale": inverse_rate_scale(fl),
        "K_T": rv["K_T"], "m0": rv["m0"], "gamma": rv["gamma"], "m_lo": rv["m_lo"],
        "m_hi": rv["m_hi"], "T_lo": cfg.actuator.output_range[0],
        "T_hi": cfg.actuator.output_range[1],
        "noise_dt": 1.0 if noise is None else noise.sample_time,
        "noise_w_std": 0.0 if noise is None else noise.w_std,
        "noise_T_std": 0.0 if noise is None else noise.T_std,
    }, float)
    gains = nn_gains(cfg.compensator, T_range=cfg.actuator.output_range)
    z = (np.zeros((2, 2)) if noise is None
         else np.ascontiguousarray(noise.standard_samples(t_end), dtype=float))
    return FusedLoop(ip, fp, _farray(rp), *(_farray(a) for a in act[1:]),
                     *(_farray(a) for a in act2[1:]), *(_farray(a) for a in inv[1:]),
                     _farray(gains), _farray(rv["knots"]), z)


def _rival_params(cfg, mode):
    """The rival compensators' parameters (placeholders for the other modes)."""
    out = {"K_T": 1.0, "m0": 1.0, "gamma": 1.0, "m_lo": 1.0, "m_hi": 1.0, "knots": ()}
    if mode == "torque_loop":
        out.update(K_T=torque_loop_gain(cfg), m0=nominal_slope(cfg))
    elif mode == "adaptive_inverse":
        lo, hi = adaptive_bounds(cfg)
        out.update(gamma=adaptive_rate(cfg), m_lo=lo, m_hi=hi, knots=adaptive_knots(cfg))
    return out


def _external(ref, disturbance):
    """``ext(t) -> [w_d, dw_d, T_d, 0, 0]`` evaluated in Python, or None if unneeded.

    (The last two, the sensor noise, are evaluated in the compiled code.)
    """
    ref_py = compiled_kernel(ref) is None
    if not ref_py and disturbance is None:
        return None

    def ext(t):
        out = np.zeros(N_EXT)
        if ref_py:  # as blocks.signal_source does
            out[0:2] = np.asarray(ref(t), dtype=float).reshape(2)
        if disturbance is not None:
            out[2] = np.asarray(disturbance(t), dtype=float).reshape(1)[0]
        return out

    return ext


def _segments(t, *signals):
    """Edges ``[0, b1, ..., t_end]`` (every signal's ``breaks``) and the grid
    indices each segment owns (a grid time on an edge belongs to the later one)."""
    t_end = float(t[-1])
    cuts = set()
    for sig in signals:
        breaks = getattr(sig, "breaks", None)
        if sig is not None and callable(breaks):
            cuts.update(float(b) for b in breaks(t_end) if t[0] < b < t_end)
    edges = [float(t[0]), *sorted(cuts), t_end]
    owned = []
    for k in range(len(edges) - 1):
        lo = np.searchsorted(t, edges[k], side="left")
        hi = len(t) if k == len(edges) - 2 else np.searchsorted(t, edges[k + 1], side="left")
        owned.append(np.arange(lo, hi))
    return edges, owned


class _SampleBreaks:
    """The noise's sample times as breaks: the compiled noise is piecewise linear
    between them, so each is an edge of the compiled integrator's segments."""

    def __init__(self, dt):
        self.dt = float(dt)

    def breaks(self, t_end):
        return list(self.dt * np.arange(1, math.ceil(t_end / self.dt)))


def _piecewise_constant(sig) -> bool:
    """True for a Python signal known to be constant between its ``breaks``
    (a :class:`~pwlcomp.StepDisturbance`, possibly inside simulate's guard)."""
    from .faults import StepDisturbance  # noqa: PLC0415 - faults imports the loop

    while hasattr(sig, "inner"):             # simulate's checking wrappers
        sig = sig.inner
    return isinstance(sig, StepDisturbance)


def simulate_fused(cfg, mode, ref, t, *, rtol, atol, method=None, max_step=np.inf,
                   guard=None, disturbance=None, noise=None, actuator_change=None,
                   inverse_model=None, stats=None):
    """Simulate ``closed_loop(cfg, mode, ref)`` through the compiled loop.

    Called by :func:`pwlcomp.simulate` with ``backend="fused"`` (arguments
    already checked there). Returns a ``control.TimeResponseData`` with the
    same outputs, states, labels and time grid as the ``"blocks"`` backend.

    ``method=None`` (the default) integrates with the compiled BDF
    (:func:`_integrate`: no step returns to Python) whenever every signal is
    compiled in or constant between its breaks; otherwise, and for a named
    ``solve_ivp`` method, ``solve_ivp`` integrates the compiled right-hand side
    (LSODA for ``None``). ``stats``, a dict, receives the solver's counts.

    Raises
    ------
    SimulationError
        If the solver fails, a state becomes non-finite, or a Python reference
        or disturbance raises ``ValueError``/``TypeError``.
    """
    if guard is None:  # called directly: the budget simulate() would give
        guard = RunGuard(int(STEPS_PER_SECOND * max(float(t[-1]), 5.0)))
    # the block diagram validates the arguments and fixes labels, layout and x0
    loop = closed_loop(cfg, mode, ref, disturbance=disturbance, noise=noise,
                       actuator_change=actuator_change, inverse_model=inverse_model)
    p = pack(cfg, mode, ref, loop.state_labels, actuator_change, inverse_model, noise,
             float(t[-1]))
    t = np.asarray(t, dtype=float)
    ext_fn = _external(ref, disturbance)
    change = actuator_change if mode != "linear" else None
    compiled = (HAVE_NUMBA and method is None and compiled_kernel(ref) is not None
                and (disturbance is None or _piecewise_constant(disturbance)))
    if compiled:
        edges, owned = _segments(t, ref, disturbance, change,
                                 None if noise is None else _SampleBreaks(noise.sample_time))
        X, reached, message = _run_compiled(loop, p, t, edges, owned, ext_fn, mode, rtol,
                                            atol, max_step, guard, stats)
    else:
        edges, owned = _segments(t, ref, disturbance, change)
        X, reached, message = _run_solve_ivp(loop, p, t, edges, owned, ext_fn, mode,
                                             method or "LSODA", rtol, atol, max_step, guard)
    ts, X = t[:reached], X[:, :reached]
    if ext_fn is None:
        EXTT = np.zeros((reached, N_EXT))
    else:   # the outputs see the signals at the grid time, as the blocks do
        try:
            EXTT = np.array([ext_fn(s) for s in ts]).reshape(reached, N_EXT)
        except (ValueError, TypeError) as exc:
            raise SimulationError(mode, float("nan"), str(exc)) from exc
    Y = _outputs(ts, np.ascontiguousarray(X.T), EXTT, p)
    resp = ct.TimeResponseData(
        ts, Y, X, np.zeros((0, reached)), params=None, issiso=loop.issiso(),
        output_labels=loop.output_labels, input_labels=loop.input_labels,
        state_labels=loop.state_labels, sysname=loop.name,
        title="Input/output response for " + loop.name,
        transpose=False, return_x=False, squeeze=None, success=message is None,
        message=message,
    )
    check_response(resp, mode, t, guard)
    return resp


def _run_compiled(loop, p, t, edges, owned, ext_fn, mode, rtol, atol, max_step, guard, stats):
    """The whole run in :func:`_integrate`; ``(X, samples reached, failure message)``."""
    n_seg = len(edges) - 1
    edges_a = np.asarray(edges, dtype=float)
    t_his = np.array([edges[k + 1] if k == n_seg - 1 else np.nextafter(edges[k + 1], edges[k])
                      for k in range(n_seg)])
    try:  # a step disturbance is constant over each segment: read it at the start
        ext_seg = (np.zeros((n_seg, N_EXT)) if ext_fn is None
                   else np.array([ext_fn(a) for a in edges[:-1]]).reshape(n_seg, N_EXT))
    except (ValueError, TypeError) as exc:
        raise SimulationError(mode, float("nan"), str(exc)) from exc
    lo = np.array([o[0] if len(o) else 0 for o in owned], dtype=np.int64)
    hi = np.array([o[-1] + 1 if len(o) else 0 for o in owned], dtype=np.int64)
    X = np.empty((loop.nstates, len(t)))
    info = np.zeros(len(_INFO))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        status = _integrate(np.array(loop.x0, dtype=float), edges_a, t_his, ext_seg, t, lo, hi,
                            X, p, float(rtol), float(atol), float(max_step),
                            int(guard.max_steps), info)
    reached = int(info[_INFO.n_out])
    guard.steps, guard.t_prev = int(info[_INFO.steps]), float(info[_INFO.t_prev])
    if stats is not None:
        stats.update({name: float(info[member]) for name, member in _INFO.__members__.items()})
    if status == _BUDGET:
        guard.t_stop = float(info[_INFO.t_stop])
        return X, reached, None     # check_response raises for the spent budget
    if status == _DIVERGED:
        reached_t = float(t[reached - 1]) if reached else 0.0
        raise SimulationError(mode, reached_t,
                              f"diverged: a state reached ±{DIVERGENCE_LIMIT:g}")
    if status == _FAILED:
        return X, reached, (f"the step size became too small at t = {info[_INFO.t]:.6g} s "
                            "(the compiled BDF could not go on)")
    return X, reached, None


def _run_solve_ivp(loop, p, t, edges, owned, ext_fn, mode, method, rtol, atol, max_step,
                   guard):
    """Each segment through ``solve_ivp``; ``(X, samples reached, failure message)``."""
    zeros = np.zeros(N_EXT)
    use_jac = HAVE_NUMBA and isinstance(method, str) and method in IMPLICIT_METHODS
    X = np.empty((loop.nstates, len(t)))
    x = np.array(loop.x0, dtype=float)
    reached, message = 0, None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            for k, idx in enumerate(owned):
                a, b = edges[k], edges[k + 1]
                last = k == len(owned) - 1
                # piecewise signals keep their left value up to the edge b
                t_hi = b if last else float(np.nextafter(b, a))
                if ext_fn is None:
                    def fun(s, y, t_hi=t_hi):
                        return _rhs(s, y, zeros, t_hi, p)

                    def jac(s, y, t_hi=t_hi):
                        return _jac(s, y, zeros, t_hi, p)
                else:
                    def fun(s, y, t_hi=t_hi):
                        return _rhs(s, y, ext_fn(min(s, t_hi)), t_hi, p)

                    def jac(s, y, t_hi=t_hi):
                        return _jac(s, y, ext_fn(min(s, t_hi)), t_hi, p)

                t_eval = t[idx] if last else np.append(t[idx], b)
                # the blocks backend's divergence stop and step budget: same event
                kwargs = {"events": guard}
                if use_jac:
                    kwargs["jac"] = jac
                sol = solve_ivp(fun, (a, b), x, method=method, t_eval=t_eval, rtol=rtol,
                                atol=atol, max_step=max_step, **kwargs)
                n_got = min(len(sol.t), len(idx))
                if n_got:  # a solver that fails before the first t_eval returns y = []
                    X[:, reached:reached + n_got] = sol.y[:, :n_got]
                reached += n_got
                if not sol.success:
                    message = "solve_ivp failed: " + sol.message
                    break
                if sol.status == 1:  # a terminal event stopped it (as in blocks: success)
                    break
                x = np.ascontiguousarray(sol.y[:, -1])
    except (ValueError, TypeError) as exc:   # raised by a Python reference/disturbance
        raise SimulationError(mode, float("nan"), str(exc)) from exc
    return X, reached, message


def compiled_cache_is_warm() -> bool:
    """True if numba's on-disk cache holds the compiled integrator (no compilation due)."""
    if not HAVE_NUMBA:  # pragma: no cover
        return True
    if _integrate.signatures:          # already compiled or loaded in this process
        return True
    try:
        return Path(_integrate._cache._cache_file._index_path).exists()
    except AttributeError:  # pragma: no cover - another numba: assume the worst
        return False


def warm_up(progress=None) -> float:
    """Compile (or load from the cache) the default path's compiled functions; the
    seconds it took.

    Worth calling in a worker's initializer, or before forking workers, so that
    no timed run pays for it. With an empty cache this compiles the fused loop
    once for the machine (10 to 20 s); ``progress``, if given, is called with a
    line saying so before, and one with the time taken after.
    """
    import time  # noqa: PLC0415

    from .params import PaperConfig  # noqa: PLC0415
    from .references import Sine  # noqa: PLC0415

    t0 = time.perf_counter()
    cold = progress is not None and not compiled_cache_is_warm()
    if cold:
        progress("compiling the fused loop for this machine, once (10 to 20 s; numba "
                 "caches it on disk)")
    cfg, ref = PaperConfig(), Sine()
    simulate_fused(cfg, "nn", ref, np.linspace(0.0, 0.01, 2), rtol=1e-3, atol=1e-6)
    seconds = time.perf_counter() - t0
    if cold:
        progress(f"compiled in {seconds:.1f} s")
    return seconds
