"""The ``"fused"`` backend: the whole closed loop as one compiled right-hand side.

The block diagram of :func:`pwlcomp.closed_loop` costs python-control a
Python call per block and per signal at every evaluation, and LSODA evaluates
the 61-state nn loop some 25 000 times per 20 s (nine in ten of them for its
finite-difference Jacobian). Here the same loop is one numba function that
*composes the very kernels the blocks call*
(:func:`~pwlcomp.actuator_kernels.actuator_output` for the actuator maps and the
backlash, :func:`~pwlcomp.actuator_kernels.inverse_output`,
:func:`~pwlcomp.blocks.plant_accel`, :func:`~pwlcomp.blocks.pi_output`,
:func:`~pwlcomp.blocks.filter_output`, :func:`~pwlcomp.compensator.nn_derivatives`,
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
from .compensator import nn_derivatives, nn_gains, nn_state_size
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
    IMPLICIT_METHODS,
    STEPS_PER_SECOND,
    RunGuard,
    SimulationError,
    check_response,
)

if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency; without it this runs as numpy

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func


__all__ = ["simulate_fused", "pack", "FusedLoop", "warm_up", "IP", "FP"]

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
    """Everything the compiled loop reads, as typed arrays (see :func:`pack`).

    Parameters
    ----------
    ip : numpy.ndarray
        int64, by :data:`IP`: the mode, reference and actuator/inverse kind
        codes, the actuator-memory, feedforward and noise flags, ``L``,
        ``n_theta`` and the state indices (``-1``: the state is absent).
    fp : numpy.ndarray
        float64, by :data:`FP`: the plant and the plant model of ``f̂``, PI,
        filter, the time of an actuator change (``inf``: none), the inverse's
        rate scale, the rivals' parameters, the actuator's output range and
        the sensor noise's sample time and standard deviations.
    rp : numpy.ndarray
        The two parameters of a built-in reference
        (:func:`~pwlcomp.references.reference_kernel`'s ``rp``; zeros when
        the reference is evaluated in Python).
    act_knots, act_values, act_slopes, act_params : numpy.ndarray
        The actuator's :class:`~pwlcomp.actuator_kernels.ActuatorKernel`
        (the ideal actuator's in mode linear).
    act2_knots, act2_values, act2_slopes, act2_params : numpy.ndarray
        The kernel of the actuator after an
        :class:`~pwlcomp.faults.ActuatorChange`, used from ``fp[FP.t_change]``
        on (the same arrays as ``act_*`` without a change).
    inv_knots, inv_values, inv_slopes, inv_params : numpy.ndarray
        The fixed inverse's :class:`~pwlcomp.actuator_kernels.InverseKernel`
        in mode inverse; in the other modes, unused placeholders (the
        actuator kernel's arrays, ``inv_params`` two zeros).
    gains : numpy.ndarray
        :func:`~pwlcomp.compensator.nn_gains` of the configuration's
        compensator, with the actuator's output range.
    knots : numpy.ndarray
        The adaptive inverse's known breakpoints
        (:func:`~pwlcomp.rivals.adaptive_knots`); empty in the other modes.
    noise : numpy.ndarray
        The sensor noise's standard-normal samples, shape ``(2, K)``
        (:meth:`~pwlcomp.faults.MeasurementNoise.standard_samples`: row 0 for
        ``w``, row 1 for ``T``); zeros of shape ``(2, 2)``, unused, without
        noise.
    """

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
    noise: np.ndarray       #: MeasurementNoise.standard_samples (2, K), or (2, 2) unused


# --------------------------------------------------------------------------
# compiled wiring (numba); every equation is a kernel from another module
# --------------------------------------------------------------------------
@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _rhs(t, x, ext, t_hi, p):
    """``dx/dt``; piecewise signals are read at ``min(t, t_hi)`` (left value at an edge)."""
    ip, fp = p.ip, p.fp
    t_sig = min(t, t_hi)
    w, w_d, dw_d, e, T_des, dT_des, u, T = _signals(t_sig, x, ext, p)
    T_m = T + ext[4] + _noise(t_sig, p, 1)     # the compensators measure T + n_T
    dx = np.zeros_like(x)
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
        dx[a:b] = nn_derivatives(x[a:b], e, w_d, T_des, dT_des, T_m, L, p.gains)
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


@njit(cache=True)
def _jac(t, x, ext, t_hi, p):
    """Forward-difference Jacobian of :func:`_rhs`, all columns in compiled code."""
    n = x.shape[0]
    f0 = _rhs(t, x, ext, t_hi, p)
    J = np.empty((n, n))
    xp = x.copy()
    for j in range(n):
        xj = x[j]
        xp[j] = xj + _SQRT_EPS * max(abs(xj), 1.0)
        h = xp[j] - xj                         # the increment actually represented
        J[:, j] = (_rhs(t, xp, ext, t_hi, p) - f0) / h
        xp[j] = xj
    return J


@njit(cache=True)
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
_COMPILED = (_signals, _noise, _actuator, _rhs, _jac, _outputs)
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


def simulate_fused(cfg, mode, ref, t, *, rtol, atol, method="LSODA", max_step=np.inf,
                   guard=None, disturbance=None, noise=None, actuator_change=None,
                   inverse_model=None):
    """Simulate ``closed_loop(cfg, mode, ref)`` through the compiled loop.

    Called by :func:`pwlcomp.simulate` with ``backend="fused"`` (arguments
    already checked there). Returns a ``control.TimeResponseData`` with the
    same outputs, states, labels and time grid as the ``"blocks"`` backend.

    Parameters
    ----------
    cfg : PaperConfig
        The configuration, without ``sampling`` (a sampled loop runs in
        :func:`~pwlcomp.fused_sampled.simulate_sampled_fused`).
    mode : str
        The loop, one of :data:`pwlcomp.MODES`.
    ref : Reference or callable
        The reference object (:func:`~pwlcomp.references.make_reference`'s
        result, not a name): a built-in one is compiled in, any other is
        called as ``ref(t) -> (w_d, dw_d)`` in Python.
    t : array_like
        The output time grid (s), increasing: the run starts from the loop's
        initial state at ``t[0]`` and ends at ``t[-1]``.
    rtol, atol : float
        The ``solve_ivp`` tolerances.
    method : str
        The ``solve_ivp`` method; the implicit ones
        (:data:`~pwlcomp.solver.IMPLICIT_METHODS`) get the compiled
        finite-difference Jacobian.
    max_step : float
        The largest solver step (s).
    guard : RunGuard, optional
        The run's divergence stop and step budget; by default a new one of
        :data:`~pwlcomp.solver.STEPS_PER_SECOND` steps per simulated second
        (at least 5 seconds' worth), as :func:`pwlcomp.simulate` gives.
    disturbance : callable, optional
        ``t -> T_d``, evaluated in Python.
    noise : MeasurementNoise, optional
        Sensor noise, evaluated in the compiled code from its samples
        (:func:`pack`).
    actuator_change : ActuatorChange, optional
        A mid-run actuator change (ignored in mode linear).
    inverse_model : Nonlinearity, optional
        The fixed inverse's assumed model (mode inverse); the true actuator
        by default.

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, w_d, e, T_des, u, T`` and the states of
        ``closed_loop(cfg, mode, ref)``, labelled as there, on ``t``
        (:func:`pwlcomp.simulate` adds the attributes ``mode``,
        ``reference`` and the boundedness check).

    Raises
    ------
    SimulationError
        If the solver fails or stops short, a state becomes non-finite or
        reaches the divergence limit, the step budget runs out
        (:func:`~pwlcomp.solver.check_response`), or a Python reference or
        disturbance raises ``ValueError``/``TypeError`` (then the error's time
        is NaN).
    ValueError, TypeError
        For bad arguments, from :func:`~pwlcomp.loop.closed_loop`.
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
    zeros = np.zeros(N_EXT)
    use_jac = HAVE_NUMBA and isinstance(method, str) and method in IMPLICIT_METHODS
    edges, owned = _segments(t, ref, disturbance,
                             actuator_change if mode != "linear" else None)

    X = np.empty((loop.nstates, len(t)))
    x = np.array(loop.x0, dtype=float)
    reached, success, message = 0, True, None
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
                    success, message = False, "solve_ivp failed: " + sol.message
                    break
                if sol.status == 1:  # a terminal event stopped it (as in blocks: success)
                    break
                x = np.ascontiguousarray(sol.y[:, -1])
    except (ValueError, TypeError) as exc:   # raised by a Python reference/disturbance
        raise SimulationError(mode, float("nan"), str(exc)) from exc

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
        transpose=False, return_x=False, squeeze=None, success=success, message=message,
    )
    check_response(resp, mode, t, guard)
    return resp


def warm_up() -> float:
    """Compile (or load from the cache) every compiled function; the seconds it took.

    Worth calling in a worker's initializer, so that no timed run pays for it.

    Returns
    -------
    float
        The wall-clock time (s) it took to evaluate the compiled right-hand
        side, Jacobian and outputs once, on the paper's nn loop.
    """
    import time  # noqa: PLC0415

    from .params import PaperConfig  # noqa: PLC0415
    from .references import Sine  # noqa: PLC0415

    t0 = time.perf_counter()
    cfg, ref = PaperConfig(), Sine()
    loop = closed_loop(cfg, "nn", ref)
    p = pack(cfg, "nn", ref, loop.state_labels)
    x, ext = np.array(loop.x0, dtype=float), np.zeros(N_EXT)
    _rhs(0.0, x, ext, math.inf, p)
    _jac(0.0, x, ext, math.inf, p)
    _outputs(np.zeros(1), x.reshape(1, -1).copy(), ext.reshape(1, -1).copy(), p)
    return time.perf_counter() - t0
