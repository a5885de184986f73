"""The ``"fused"`` backend of the sampled-data loop: one compiled loop over the samples.

No ODE solver: between two samples the plant and the actuator step exactly
(:func:`pwlcomp.blocks.servo.plant_step`,
:func:`~pwlcomp.nonlinearity.kernels.actuator_sample`) and the controller is
:func:`pwlcomp.loops.discrete.controller_step` — the kernels the discrete blocks of
:func:`pwlcomp.loops.sampled.sampled_loop` call, compiled in, so the two backends do
the same arithmetic. The state layout, labels and initial state come from the
block diagram (built in a few milliseconds); Python callables (a reference, a
disturbance, sensor noise) are evaluated at the sample instants before the
loop runs.
"""

from __future__ import annotations

import math
import threading

import control as ct
import numpy as np

from ..._jit import HAVE_NUMBA, check_cache, njit_free, size_type
from ...blocks.observer import OBSERVER_STATES
from ...blocks.servo import _friction_args, plant_step, plant_substeps
from ...errors import SimulationError
from ...loops.discrete import controller_arrays, controller_step, quantize
from ...loops.layout import state_layout
from ...loops.modes import LOOP_OUTPUTS
from ...loops.scenario import Scenario
from ...nonlinearity.kernels import actuator_sample
from ...params.compensators import CompensatorParams
from ...params.paper import sampling_of
from ...signals.faults import signal_values
from ...signals.references import compiled_kernel, reference_kernel
from ..guard import DIVERGED, DIVERGENCE_LIMIT, RunGuard, Solver

if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func

__all__ = ["simulate_sampled_fused", "warm_up_sampled"]

#: the hidden size the non-NN modes' loop is compiled for (the default's: see _hidden)
_DEFAULT_HIDDEN = CompensatorParams().hidden
#: the Python-evaluated signals at each sample: [w_d, T_d, n_w, n_T]
N_EXT = 4


@njit_free(cache=True)
def _run(X, Y, t, ext, ref_code, rp, x0, nc, cp, layout, gains, ik, iv, isl, ip, plant,
         n_sub, a1, a2, t_change, delay, qw, qT, hidden, scratch):
    """The sampled loop over ``t``, written into the states ``X`` ``(n + 1, n_states)``
    and the outputs ``Y`` ``(6, n)``; returns the samples reached.

    Row ``k`` of ``X`` is the loop's state at sample ``k``, in the order of
    the interconnection (:func:`pwlcomp.loops.layout.state_layout`, whose
    initial state is ``x0``): the controller's ``nc`` states (in that order,
    :func:`~pwlcomp.loops.discrete.controller_arrays`), the delay line's
    ``delay``, the plant's ``w`` and ``T_held``, then the actuator's memory if
    it has one. The controller writes its next state straight into the next
    row. ``plant = [M, B, fc, fv, vs, Ts]``; ``a1``/``a2`` the actuator kernel
    before/after a change, as ``(kind, knots, values, slopes, params)``;
    ``hidden`` the network's size as :func:`~pwlcomp._jit.size_type` (compiled in);
    ``scratch`` the controller's work array (at least its state's length).

    Compiled without numba's reference counting (``_nrt=False``): the loop makes no
    array, and each row and slice it hands on would otherwise cost two atomic
    operations a sample, 70 % of the linear loop's time (``perf``: 3.1 against 1.1 ms
    for 20 s at 1 kHz). The same arithmetic, bit for bit.

    The run stops at the first sample ``k`` where a state is not strictly
    inside ``±DIVERGENCE_LIMIT`` (NaN included) or an output is not finite,
    and returns ``k``: the check of
    :func:`~pwlcomp.simulation.guard.check_sampled_response`, made as it runs.
    """
    n1 = t.shape[0]
    ns = x0.shape[0]
    iw = nc + delay                           # the plant's w, then T_held, then m
    has_m = ns > iw + 2
    for i in range(ns):                       # (a slice assignment would need numba's runtime)
        X[0, i] = x0[i]
    M, B, fc, fv, vs, Ts = plant[0], plant[1], plant[2], plant[3], plant[4], plant[5]
    for k in range(n1):
        row = X[k]
        nxt = X[k + 1]
        inside = True
        for i in range(ns):                   # every state, as the blocks' guard sees them
            inside &= abs(row[i]) < DIVERGENCE_LIMIT
        if not inside:                        # diverged (or NaN): stop here
            return k
        w, T_held = row[iw], row[iw + 1]
        m = row[iw + 2] if has_m else 0.0
        if ref_code >= 0:
            w_d = reference_kernel(ref_code, rp, t[k])[0]
        else:
            w_d = ext[k, 0]
        w_m = quantize(w + ext[k, 2], qw)
        T_m = quantize(T_held + ext[k, 3], qT)
        u, T_des = controller_step(row[:nc], nxt[:nc], w_d, w_m, T_m, cp, layout, gains,
                                   ik, iv, isl, ip, scratch, hidden)
        if delay == 0:
            u_app = u
        else:
            u_app = row[nc]
            for i in range(nc, iw - 1):
                nxt[i] = row[i + 1]
            nxt[iw - 1] = u
        if t[k] >= t_change:
            T, m_next = actuator_sample(a2[0], m, u_app, a2[1], a2[2], a2[3], a2[4], Ts)
        else:
            T, m_next = actuator_sample(a1[0], m, u_app, a1[1], a1[2], a1[3], a1[4], Ts)
        e = w_d - w_m
        Y[0, k], Y[1, k], Y[2, k], Y[3, k], Y[4, k], Y[5, k] = w, w_d, e, T_des, u, T
        # v - v is 0 for a finite v, NaN otherwise (w is a state, checked above)
        if not (w_d - w_d) + (e - e) + (T_des - T_des) + (u - u) + (T - T) == 0.0:
            return k
        nxt[iw] = plant_step(w, T, ext[k, 1], M, B, fc, fv, vs, Ts, n_sub)
        nxt[iw + 1] = T
        if has_m:
            nxt[iw + 2] = m_next
    return n1


#: the hash of every source compiled into :func:`_run` (``discrete``'s steps, the
#: kernels, their constants), part of its cache's stamp: after a change the cache misses
_KERNEL_DIGEST = check_cache([_run])


def _external(ref, disturbance, noise, t, compiled):
    """``[w_d, T_d, n_w, n_T]`` at each sample, from the Python-evaluated signals."""
    ext = np.zeros((t.shape[0], N_EXT))
    if compiled is None:
        ext[:, 0] = [ref(s)[0] for s in t]
    if disturbance is not None:
        ext[:, 1] = signal_values(disturbance, t)
    if noise is not None:
        ext[:, 2:4] = signal_values(noise, t).T
    return ext


#: the largest workspace kept between runs (float64 values: 64 MB)
WORKSPACE_KEPT = 8 * 2**20
_kept = threading.local()


def _workspace(n: int, n_states: int):
    """``(X, Y)``: room for ``n + 1`` states and ``n`` outputs of a run, reused.

    Each thread keeps one buffer of at most :data:`WORKSPACE_KEPT` values
    between runs (a longer run gets a fresh one): a fresh array of a few
    megabytes costs the operating system a page fault per 4 kB the first
    time it is written (here about as long as the loop itself), a reused
    one nothing. The response copies the values out, so the buffer is never
    part of a result.
    """
    size = (n + 1) * n_states + 6 * n
    buf = getattr(_kept, "buffer", None)
    if buf is None or buf.size < size:
        buf = np.empty(size)
        if size <= WORKSPACE_KEPT:
            _kept.buffer = buf
    X = buf[:(n + 1) * n_states].reshape(n + 1, n_states)
    Y = buf[(n + 1) * n_states:size].reshape(6, n)
    return X, Y


#: samples per piece of a run that keeps no states (:func:`_run_in_pieces`); ``None``: as
#: many as the kept workspace (:data:`WORKSPACE_KEPT`) holds
PIECE: int | None = None


def _run_in_pieces(t, ext, x0, head, tail):
    """:func:`_run` over ``t`` in pieces, each starting from the state the previous one
    reached: ``(samples reached, outputs (6, n))``.

    The same arithmetic on the same values as one call over ``t`` (every state is in the
    row handed on, the times and signals are the absolute ones), bit for bit, with room
    for one piece's states instead of the run's: a piece is as long as the kept workspace
    holds (:data:`PIECE`; 120 000 samples of the nn loop, so a 1 kHz run of 20 s is one
    piece), where a 0.1 ms run of the nn loop would otherwise write 100 MB of states
    into a fresh array, each page of it a fault the first time.
    """
    n, ns = len(t), x0.shape[0]
    piece = PIECE or max(1, WORKSPACE_KEPT // (ns + 6) - 1)
    if n <= piece:  # one piece: the workspace's outputs (the response copies them out)
        X, Y = _workspace(n, ns)
        return _run(X, Y, t, ext, *head, x0, *tail), Y  # type: ignore[call-arg]
    Y = np.empty((6, n))
    x = x0
    for a in range(0, n, piece):
        b = min(a + piece, n)
        X, Yp = _workspace(b - a, ns)
        k = _run(X, Yp, t[a:b], ext[a:b], *head, x, *tail)  # type: ignore[call-arg]
        Y[:, a:b] = Yp
        if k < b - a:
            return a + k, Y
        x = X[b - a].copy()  # (the workspace is the next piece's)
    return n, Y


def _hidden(mode: str, cfg):
    """The network's size for :func:`_run`, as a type: the loop is compiled for it.

    Only mode ``"nn"`` reads it; the other modes get the default's (8), so that they
    run the loop compiled at install (:mod:`~pwlcomp.simulation.fused.precompile`)
    whatever the configuration's ``hidden``. Another size compiles its own loop on
    its first run (then cached): about ten seconds, for about a tenth of the run time
    (the hidden layer's loops unrolled).
    """
    return size_type(cfg.compensator.hidden if mode == "nn" else _DEFAULT_HIDDEN)


def _kernel_tuple(nl):
    k = nl.kernel()
    return (int(k.kind), k.knots, k.values, k.slopes, k.params)


def simulate_sampled_fused(scenario: Scenario, solver: Solver | None = None,
                           guard: RunGuard | None = None):
    """Simulate ``scenario``'s sampled loop through the compiled loop over its samples.

    A runner of :data:`pwlcomp.simulation.backends.BACKENDS` (its rules): the
    same outputs, states and labels as the ``"blocks"`` backend, the layout and
    initial state from :func:`pwlcomp.loops.layout.state_layout`. Python signals (a
    reference, a disturbance, sensor noise) are read at the sample instants
    before the loop runs; an actuator change acts from the first sample at or
    after its ``time`` (none in mode linear).

    Parameters
    ----------
    scenario : Scenario
        A sampled loop, with its sample instants ``t``.
    solver : Solver, optional
        Unused: the loop is exact between samples.
    guard : RunGuard, optional
        Unused: every sample's state is checked against the limits instead.

    Returns
    -------
    control.TimeResponseData
        The same outputs, states and labels as the ``"blocks"`` backend.

    Raises
    ------
    SimulationError
        If the loop diverges, or a Python signal fails.
    """
    cfg, mode, ref = scenario.config, scenario.mode, scenario.reference
    disturbance, noise = scenario.disturbance, scenario.noise
    lay = state_layout(scenario)
    t = np.ascontiguousarray(scenario.grid)
    s = sampling_of(cfg)
    cp, layout_, gains, inv, xc0, names = controller_arrays(cfg, mode, scenario.inverse_model)
    nl, change = scenario.actuator, scenario.change
    fc, fv, vs = _friction_args(cfg.plant)
    n_sub = plant_substeps(s.Ts, cfg.plant.M, cfg.plant.B, fc, fv, vs)
    kernel = compiled_kernel(ref)
    ref_code, rp = (-1, (0.0, 0.0)) if kernel is None else kernel
    try:
        ext = _external(ref, disturbance, noise, t, kernel)
    except (ValueError, TypeError) as exc:   # raised by a Python reference/disturbance
        raise SimulationError(mode, float("nan"), str(exc)) from exc
    a1 = _kernel_tuple(nl)
    a2 = a1 if change is None else _kernel_tuple(change.actuator)
    plant = np.array([cfg.plant.M, cfg.plant.B, fc, fv, vs, s.Ts])
    comp = scenario.compensator
    _check_order(lay, names, "" if comp is None else comp.block_name + "_", s.delay)
    ns = len(lay.state_labels)
    x0 = np.asarray(lay.x0, dtype=float)
    # _run's parameters after (X, Y, t, ext) but x0, and after x0
    head = (ref_code, np.array(rp, dtype=float))
    tail = (len(xc0), cp, layout_, gains, *inv, plant, n_sub, a1, a2,
            math.inf if change is None else float(change.time), s.delay, s.w_quantum,
            s.T_quantum, _hidden(mode, cfg), np.empty(max(len(xc0), 1)))
    if scenario.states:
        X, Y = _workspace(len(t), ns)
        # (numba's Dispatcher.__call__ is typed with fewer parameters than _run has)
        n = _run(X, Y, t, ext, *head, x0, *tail)  # type: ignore[call-arg]
        # the states as (n_states, n): a view of the rows; TimeResponseData copies them out
        states, labels = X[:-1].T, lay.state_labels
    else:
        n, Y = _run_in_pieces(t, ext, x0, head, tail)
        states, labels = np.zeros((0, len(t))), []
    if n < len(t):  # stopped at sample n: a state left the limits (or the numbers)
        raise SimulationError(mode, float(t[n]), DIVERGED)
    resp = ct.TimeResponseData(
        t, Y, states, np.zeros((0, len(t))), params=None,
        issiso=False, output_labels=list(LOOP_OUTPUTS), input_labels=lay.input_labels,
        state_labels=labels, sysname=lay.name,
        title="Input/output response for " + lay.name, transpose=False, return_x=False,
        squeeze=None,
    )
    return resp


def warm_up_sampled() -> None:
    """Load the compiled sampled loop and its bound's kernel (from numba's cache, or
    compile them) in this process, on a short run of the paper's nn loop.

    What ``pip install .`` compiles into the package
    (:mod:`pwlcomp.simulation.fused.precompile`), and worth calling before forking
    workers (:func:`pwlcomp.studies.pool.local_pool`): each would otherwise load it
    itself, a few tenths of a second each.
    """
    from ...analysis.bounds import discrete_l1_norm  # noqa: PLC0415 - a cycle at import
    from ...params.paper import PaperConfig  # noqa: PLC0415
    from ...params.sampling import SamplingParams  # noqa: PLC0415
    from ...signals.references import Sine  # noqa: PLC0415

    cfg = PaperConfig(sampling=SamplingParams(1e-3))
    simulate_sampled_fused(Scenario(cfg, "nn", Sine(), t=np.arange(3) * 1e-3))
    discrete_l1_norm([0.5], [1.0, -0.5])  # the sampled loop's bound (its impulse response)


def _check_order(lay, ctrl_names, comp_prefix, delay) -> None:
    """Check that the compiled loop's state order is the interconnection's.

    The controller's states (:func:`~pwlcomp.loops.discrete.controller_arrays`:
    ``xi``, the observer's, the filter's ``z`` and the compensator's, in the
    diagram's order), the delay line's, then the plant's ``w``, ``T_held`` and
    the actuator's ``m``: :func:`_run` writes each row in this order, which must
    be that of ``lay`` (:func:`pwlcomp.loops.layout.state_layout`).
    """
    prefix = {"xi": "pi_", "z": "filter_", **{n: "observer_" for n in OBSERVER_STATES}}
    names = [prefix.get(n, comp_prefix) + n for n in ctrl_names]
    names += [f"delay_u[{i}]" for i in range(delay)] + ["plant_w", "plant_T_held"]
    if len(lay.state_labels) > len(names):
        names.append("plant_m")
    if names != list(lay.state_labels):  # pragma: no cover - a bug, not a user error
        raise AssertionError(f"the compiled loop's states {names} are not {lay.state_labels}")
