"""The ``"fused"`` backend: the whole closed loop compiled, and integrated in compiled code.

The block diagram of :func:`pwlcomp.closed_loop` costs python-control a
Python call per block and per signal at every evaluation. Here the same loop
is one numba function (:mod:`pwlcomp.simulation.fused.rhs`) that *composes the very
kernels the blocks call* -- so there is no second copy of an equation -- and
the run is integrated by a compiled variable-order BDF
(:mod:`pwlcomp.simulation.fused.bdf`) that calls it without ever returning to Python.
This module packs the parameters, drives the run and checks the result.

::

    ext = [w_d, dw_d, T_d, 0, 0] ──┐   (Python: a step disturbance, per segment)
    x ──▶ _signals ──▶ (w, w_d, dw_d, e, T_des, dT_des, u, T)
              │                      │
              └──▶ _rhs_into = dx/dt ◀┘ ──▶ _jac_columns (finite differences)
                        ▲
              _integrate (BDF, every segment, the run guard) ──▶ X on the grid ──▶ _outputs

* One compiled function serves every mode and actuator: integer flags select
  the wiring, so there is one compilation, once per machine: ``cache=True``
  stores it on disk, later processes load it, and ``pip install .`` ships it
  (:mod:`pwlcomp.simulation.fused.precompile`; :readme:`Performance` has the
  times).
  numba's cache only watches a function's own file, so a hash of every module
  the compiled ones import from is part of its stamp (``_KERNEL_DIGEST``): an
  entry compiled from an edited kernel's old version is never loaded.
* The built-in references and the sensor noise are evaluated inside the
  compiled code; a step disturbance is constant over each segment and read
  once per segment; any other Python callable (a reference, a disturbance)
  sends the run to ``solve_ivp`` (LSODA), which calls it at every evaluation.
* The run is integrated piecewise between the ``breaks()`` of the reference,
  the disturbance, an actuator change and (compiled path) the noise samples,
  each signal held at its left value up to an edge, so a square wave's edges
  and the noise's kinks are exact instead of being found by step rejection.
* ``method="LSODA"`` (or any ``solve_ivp`` method) integrates the same
  compiled right-hand side through ``solve_ivp``; the implicit ones get the
  compiled finite-difference Jacobian.
* The state layout, labels and initial state come from the loop's parts,
  which the block diagram is built from too (:func:`pwlcomp.loops.layout.state_layout`;
  no ``NonlinearIOSystem`` is built); the arguments were checked once, into the
  :class:`~pwlcomp.loops.scenario.Scenario`; the divergence stop, step budget
  and final checks are :mod:`pwlcomp.simulation.guard`'s (the run's
  :class:`~pwlcomp.simulation.guard.RunGuard`: the compiled BDF counts its
  accepted steps against the same budget), so the two backends cannot
  disagree on them.
* Parameters reach the compiled code by name: :data:`IP` and :data:`FP` list
  the entries of the two parameter arrays once, and :func:`pack` fills them
  by those names, so adding a parameter is one name and one value.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from ... import _jit
from ..._jit import HAVE_NUMBA
from ...blocks.filter import inverse_rate_scale
from ...blocks.servo import _friction_args
from ...compensators.nn import nn_gains
from ...errors import SimulationError
from ...loops.discrete import COMPENSATOR_CP
from ...loops.layout import Layout, state_layout
from ...loops.modes import LOOP_OUTPUTS, MODE_CODE
from ...loops.scenario import Scenario
from ...nonlinearity.kernels import STATIC_MAP
from ...signals.references import breaks_of, compiled_kernel
from ..guard import (
    DIVERGENCE_LIMIT,
    IMPLICIT_METHODS,
    STEPS_PER_SECOND,
    RunGuard,
    Solver,
    check_response,
)
from . import bdf as fused_bdf
from . import rhs as fused_rhs
from .bdf import _BUDGET, _DIVERGED, _FAILED, _INFO, _NONFINITE, _integrate
from .rhs import EXTERNAL, FP, IP, N_EXT, _jac, _outputs, _rhs

__all__ = ["simulate_fused", "pack", "FusedLoop", "warm_up", "compiled_cache_is_warm"]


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
        (:func:`~pwlcomp.signals.references.reference_kernel`'s ``rp``; zeros when
        the reference is evaluated in Python).
    act_knots, act_values, act_slopes, act_params : numpy.ndarray
        The actuator's :class:`~pwlcomp.nonlinearity.kernels.ActuatorKernel`
        (the ideal actuator's in mode linear).
    act2_knots, act2_values, act2_slopes, act2_params : numpy.ndarray
        The kernel of the actuator after an
        :class:`~pwlcomp.signals.faults.ActuatorChange`, used from ``fp[FP.t_change]``
        on (the same arrays as ``act_*`` without a change).
    inv_knots, inv_values, inv_slopes, inv_params : numpy.ndarray
        The fixed inverse's :class:`~pwlcomp.nonlinearity.kernels.InverseKernel`
        in mode inverse; in the other modes, unused placeholders (the
        actuator kernel's arrays, ``inv_params`` two zeros).
    gains : numpy.ndarray
        :func:`~pwlcomp.compensators.nn.nn_gains` of the configuration's
        compensator, with the actuator's output range.
    knots : numpy.ndarray
        The adaptive inverse's known breakpoints
        (:func:`~pwlcomp.compensators.adaptive_inverse.adaptive_knots`); empty in the other modes.
    noise : numpy.ndarray
        The sensor noise's standard-normal samples, shape ``(2, K)``
        (:meth:`~pwlcomp.signals.faults.MeasurementNoise.standard_samples`: row 0 for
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
# the compiled cache must follow the kernels
# --------------------------------------------------------------------------
def _compiled() -> list:
    """Every compiled function of the fused backend (its two compiled modules)."""
    return [f for mod in (fused_rhs, fused_bdf) for f in vars(mod).values()
            if hasattr(f, "py_func") and getattr(f.py_func, "__module__", "") == mod.__name__]


#: the hash of every source compiled into the fused backend, part of its cache's stamp
#: (:func:`pwlcomp._jit.check_cache`: an entry compiled from another kernel, or another
#: constant such as ``solver.DIVERGENCE_LIMIT``, is never loaded)
_KERNEL_DIGEST = _jit.check_cache(_compiled())


# --------------------------------------------------------------------------
# Python side
# --------------------------------------------------------------------------
def _farray(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1))


def pack(scenario: Scenario, lay: Layout | None = None) -> FusedLoop:
    """The typed arrays the compiled loop reads, for ``scenario``'s continuous loop.

    The state indices are looked up by name in the loop's layout
    (:func:`pwlcomp.loops.layout.state_layout`, the block diagram's), and every
    parameter is bound by name (:data:`IP`, :data:`FP`) from the blocks' own
    parameters and the compensator's
    (:meth:`~pwlcomp.compensators.base.Compensator.compiled_params`).

    Parameters
    ----------
    scenario : Scenario
        The continuous loop, with its grid ``t`` (how many noise samples are
        needed).
    lay : Layout, optional
        Its layout (computed if not given).

    Returns
    -------
    FusedLoop
    """
    cfg, mode, comp, noise = scenario.config, scenario.mode, scenario.compensator, scenario.noise
    lay = state_layout(scenario) if lay is None else lay
    act = scenario.actuator.kernel()
    change = scenario.change
    act2 = act if change is None else change.actuator.kernel()
    params = {} if comp is None else comp.compiled_params(cfg, scenario.model)
    inv = params.get("inverse", act._replace(kind=STATIC_MAP, params=np.zeros(2)))
    kernel = compiled_kernel(scenario.reference)
    ref_code, rp = (EXTERNAL, (0.0, 0.0)) if kernel is None else kernel
    knots = params.get("knots", ())
    names = [] if comp is None else [f"{comp.block_name}_{n}" for n in comp.state_names(cfg)]
    start = lay.position(names[0]) if names else -1
    ip = _by_name(IP, {
        "mode": MODE_CODE[mode], "ref": ref_code, "act_kind": act.kind,
        "act_memory": int(scenario.actuator.nstates > 0), "inv_kind": inv.kind,
        "L": cfg.compensator.hidden, "feedforward": int(cfg.pi.feedforward),
        "w": lay.position("plant_w"), "xi": lay.position("pi_xi"), "z": lay.position("filter_z"),
        "comp": start, "m": lay.position("actuator_m"),
        "n_theta": len(knots) + 1, "noise": int(noise is not None),
    }, np.int64)
    fc, fv, vs = _friction_args(cfg.plant)
    pl, pi, fl = cfg.plant, cfg.pi, cfg.filter
    fp = _by_name(FP, {
        "M": pl.M, "B": pl.B, "fc": fc, "fv": fv, "vs": vs,
        # f̂'s model of the plant (closed_loop: pi_controller(cfg.pi, cfg.plant))
        "M_hat": pl.M, "B_hat": pl.B, "fc_hat": fc, "fv_hat": fv, "vs_hat": vs,
        "Kp": pi.Kp, "Ki": pi.Ki, "robust_gain": pi.robust_gain, "delta": pi.delta,
        "pole": fl.pole, "gain": fl.gain,
        "t_change": math.inf if change is None else float(change.time),
        "inv_scale": inverse_rate_scale(fl),
        **{k: params.get(k, v0) for k, v0 in COMPENSATOR_CP.items()},
        "T_lo": cfg.actuator.output_range[0], "T_hi": cfg.actuator.output_range[1],
        "noise_dt": 1.0 if noise is None else noise.sample_time,
        "noise_w_std": 0.0 if noise is None else noise.w_std,
        "noise_T_std": 0.0 if noise is None else noise.T_std,
    }, float)
    gains = nn_gains(cfg.compensator, T_range=cfg.actuator.output_range)
    t_end = 0.0 if scenario.t is None else float(scenario.t[-1])
    z = (np.zeros((2, 2)) if noise is None
         else np.ascontiguousarray(noise.standard_samples(t_end), dtype=float))
    # the fields in declaration order (mypy cannot count starred arguments)
    return FusedLoop(ip, fp, _farray(rp), *(_farray(a) for a in act[1:]),  # type: ignore[call-arg]
                     *(_farray(a) for a in act2[1:]), *(_farray(a) for a in inv[1:]),
                     _farray(gains), _farray(knots), z)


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
        cuts.update(float(b) for b in breaks_of(sig, t_end) if t[0] < b < t_end)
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
    from ...signals.faults import StepDisturbance  # noqa: PLC0415 - faults imports the loop

    while hasattr(sig, "inner"):             # simulate's checking wrappers
        sig = sig.inner
    return isinstance(sig, StepDisturbance)


def simulate_fused(scenario: Scenario, solver: Solver, guard: RunGuard | None = None, *,
                   stats=None):
    """Simulate ``scenario``'s continuous loop through the compiled loop.

    A runner of :data:`pwlcomp.simulation.backends.BACKENDS` (its rules):
    the same outputs, states, labels and time grid as the ``"blocks"``
    backend, the layout and initial state from
    :func:`pwlcomp.loops.layout.state_layout`.

    Parameters
    ----------
    scenario : Scenario
        A continuous loop, with its output grid ``t``. A built-in reference
        is compiled in, any other is called as ``ref(t) -> (w_d, dw_d)`` in
        Python; a step disturbance is read once per segment, any other
        disturbance at every evaluation (then through ``solve_ivp``).
    solver : Solver
        ``method="auto"``: the compiled BDF (:func:`_integrate`: no step
        returns to Python) whenever every signal is compiled in or constant
        between its breaks, else LSODA through ``solve_ivp``. A ``solve_ivp``
        method integrates the compiled right-hand side through ``solve_ivp``;
        the implicit ones (:data:`~pwlcomp.simulation.guard.IMPLICIT_METHODS`)
        get the compiled finite-difference Jacobian.
    guard : RunGuard, optional
        The run's divergence stop and step budget; by default a new one of
        :data:`~pwlcomp.simulation.guard.STEPS_PER_SECOND` steps per simulated
        second (at least 5 seconds' worth), as :func:`pwlcomp.simulate` gives.
    stats : dict, optional
        Receives the compiled BDF's counts (steps, rejections, right-hand
        side evaluations, Jacobians, LU factorisations; :data:`_INFO`).

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, w_d, e, T_des, u, T`` and the loop's states on ``t``
        (:func:`pwlcomp.simulate` adds the attributes ``mode``,
        ``reference`` and the bounded-ness check).

    Raises
    ------
    SimulationError
        If the solver fails or stops short, a state becomes non-finite or
        reaches the divergence limit, the step budget runs out
        (:func:`~pwlcomp.simulation.guard.check_response`), or a Python
        reference or disturbance raises ``ValueError``/``TypeError`` (then the
        error's time is NaN).
    """
    mode, ref, disturbance = scenario.mode, scenario.reference, scenario.disturbance
    noise = scenario.noise
    t = scenario.grid
    if guard is None:  # called directly: the budget simulate() would give
        guard = RunGuard(int(STEPS_PER_SECOND * max(float(t[-1]), 5.0)))
    lay = state_layout(scenario)
    p = pack(scenario, lay)
    ext_fn = _external(ref, disturbance)
    change = scenario.change
    method, rtol, atol, max_step = solver.method, solver.rtol, solver.atol, solver.max_step
    compiled = (HAVE_NUMBA and method == "auto" and compiled_kernel(ref) is not None
                and (disturbance is None or _piecewise_constant(disturbance)))
    if compiled:
        edges, owned = _segments(t, ref, disturbance, change,
                                 None if noise is None else _SampleBreaks(noise.sample_time))
        X, reached, message = _run_compiled(lay, p, t, edges, owned, ext_fn, mode, rtol,
                                            atol, max_step, guard, stats)
    else:
        edges, owned = _segments(t, ref, disturbance, change)
        X, reached, message = _run_solve_ivp(lay, p, t, edges, owned, ext_fn, mode,
                                             "LSODA" if method == "auto" else method, rtol,
                                             atol, max_step, guard)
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
        ts, Y, X, np.zeros((0, reached)), params=None, issiso=False,
        output_labels=list(LOOP_OUTPUTS), input_labels=lay.input_labels,
        state_labels=lay.state_labels, sysname=lay.name,
        title="Input/output response for " + lay.name,
        transpose=False, return_x=False, squeeze=None, success=message is None,
        message=message,
    )
    check_response(resp, mode, t, guard)
    return resp


def _run_compiled(lay, p, t, edges, owned, ext_fn, mode, rtol, atol, max_step, guard, stats):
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
    X = np.empty((len(lay.x0), len(t)))
    info = np.zeros(len(_INFO))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        status = _integrate(np.array(lay.x0, dtype=float), edges_a, t_his, ext_seg, t, lo, hi,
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
    if status == _NONFINITE:
        return X, reached, (f"a state or its rate is not finite at t = {info[_INFO.t]:.6g} s "
                            "(the compiled BDF cut its step to nothing)")
    if status == _FAILED:
        return X, reached, (f"the step size became too small at t = {info[_INFO.t]:.6g} s: "
                            "the loop is discontinuous there (an exact sign, delta = 0?) or "
                            "far too stiff for the compiled BDF")
    return X, reached, None


def _run_solve_ivp(lay, p, t, edges, owned, ext_fn, mode, method, rtol, atol, max_step,
                   guard):
    """Each segment through ``solve_ivp``; ``(X, samples reached, failure message)``."""
    zeros = np.zeros(N_EXT)
    use_jac = HAVE_NUMBA and isinstance(method, str) and method in IMPLICIT_METHODS
    X = np.empty((len(lay.x0), len(t)))
    x = np.array(lay.x0, dtype=float)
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
    """Whether the compiled integrator is loaded, or in numba's on-disk cache.

    Returns
    -------
    bool
        False when the next fused run will compile: an empty or stale cache,
        or one compiled for another CPU (a wheel built elsewhere).
    """
    if not HAVE_NUMBA:  # pragma: no cover
        return True
    if _integrate.signatures:          # already compiled or loaded in this process
        return True
    try:  # numba's index: {} if stale; keyed by (signature, this CPU's magic tuple, code)
        index = _integrate._cache._cache_file._load_index()  # type: ignore[attr-defined]
        magic = _integrate.targetctx.codegen().magic_tuple()  # type: ignore[attr-defined]
    except Exception:  # pragma: no cover - another numba, or an unreadable index
        return False
    return any(isinstance(key, tuple) and len(key) > 1 and key[1] == magic for key in index)



def warm_up(progress=None) -> float:
    """Compile (or load from the cache) the default path's compiled functions.

    Worth calling in a worker's initializer, or before forking workers, so that
    no timed run pays for it. With an empty cache this compiles the fused loop
    once for the machine (10 to 20 s).

    Parameters
    ----------
    progress : callable, optional
        Called with one line of text before a compilation (none when the
        cache is warm) and one with the time it took.

    Returns
    -------
    float
        The wall-clock time (s) it took to simulate the paper's nn loop over
        one output step (compilation or cache load included).
    """
    import time  # noqa: PLC0415

    from ...params.paper import PaperConfig  # noqa: PLC0415
    from ...signals.references import Sine  # noqa: PLC0415

    t0 = time.perf_counter()
    cold = progress is not None and not compiled_cache_is_warm()
    if cold:
        progress("compiling the fused loop for this machine, once (10 to 20 s; numba "
                 "caches it on disk)")
    scenario = Scenario(PaperConfig(), "nn", Sine(), t=np.linspace(0.0, 0.01, 2))
    simulate_fused(scenario, Solver(rtol=1e-3, atol=1e-6))
    seconds = time.perf_counter() - t0
    if cold:
        progress(f"compiled in {seconds:.1f} s")
    return seconds
