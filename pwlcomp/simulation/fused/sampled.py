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

import control as ct
import numpy as np

from ..._jit import HAVE_NUMBA, check_cache
from ...blocks.observer import OBSERVER_STATES
from ...blocks.servo import _friction_args, plant_step, plant_substeps
from ...errors import SimulationError
from ...loops.discrete import controller_arrays, controller_step, quantize
from ...loops.layout import state_layout
from ...loops.modes import LOOP_OUTPUTS
from ...loops.scenario import Scenario
from ...nonlinearity.kernels import actuator_sample
from ...params.paper import sampling_of
from ...signals.references import compiled_kernel, reference_kernel
from ..guard import DIVERGED, DIVERGENCE_LIMIT, RunGuard, Solver, check_sampled_response

if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func

__all__ = ["simulate_sampled_fused"]

#: the Python-evaluated signals at each sample: [w_d, T_d, n_w, n_T]
N_EXT = 4


@njit(cache=True)
def _run(t, ext, ref_code, rp, x0, cp, layout, gains, ik, iv, isl, ip, plant, n_sub,
         a1, a2, t_change, m0, T0, delay, qw, qT, slot, n_states):
    """The sampled loop over ``t``; returns outputs ``(6, n)``, states ``(n_states, n)``
    and the samples reached.

    ``plant = [M, B, fc, fv, vs, Ts]``; ``a1``/``a2`` the actuator kernel
    before/after a change, as ``(kind, knots, values, slopes, params)``. ``slot``
    places the loop's states in the rows of the interconnection's order: the
    controller's ``nc`` states, then the delay line's ``delay``, then the plant's
    ``w``, ``T_held`` and the actuator's memory ``m`` (``-1``: absent).
    """
    n1 = t.shape[0]
    nc = x0.shape[0]
    Y = np.empty((6, n1))
    X = np.empty((n_states, n1))
    sw, sT, sm = slot[nc + delay], slot[nc + delay + 1], slot[nc + delay + 2]
    x = x0.copy()
    xn = np.empty(nc)
    scratch = np.empty(max(nc, 1))
    buf = np.zeros(max(delay, 1))
    M, B, fc, fv, vs, Ts = plant[0], plant[1], plant[2], plant[3], plant[4], plant[5]
    w, T_held, m = 0.0, T0, m0
    for k in range(n1):
        X[sw, k], X[sT, k] = w, T_held
        if sm >= 0:
            X[sm, k] = m
        big = max(abs(w), abs(T_held), abs(m))
        for i in range(nc):
            X[slot[i], k] = x[i]
            big = max(big, abs(x[i]))
        for i in range(delay):                 # every state, as the blocks' guard sees them
            X[slot[nc + i], k] = buf[i]
            big = max(big, abs(buf[i]))
        if not big < DIVERGENCE_LIMIT:         # diverged (or NaN): stop here
            return Y, X, k
        if ref_code >= 0:
            w_d = reference_kernel(ref_code, rp, t[k])[0]
        else:
            w_d = ext[k, 0]
        w_m = quantize(w + ext[k, 2], qw)
        T_m = quantize(T_held + ext[k, 3], qT)
        u, T_des = controller_step(x, xn, w_d, w_m, T_m, cp, layout, gains, ik, iv, isl, ip,
                                   scratch)
        if delay == 0:
            u_app = u
        else:
            u_app = buf[0]
            for i in range(delay - 1):
                buf[i] = buf[i + 1]
            buf[delay - 1] = u
        if t[k] >= t_change:
            T, m_next = actuator_sample(a2[0], m, u_app, a2[1], a2[2], a2[3], a2[4], Ts)
        else:
            T, m_next = actuator_sample(a1[0], m, u_app, a1[1], a1[2], a1[3], a1[4], Ts)
        Y[0, k], Y[1, k], Y[2, k], Y[3, k], Y[4, k], Y[5, k] = w, w_d, w_d - w_m, T_des, u, T
        w = plant_step(w, T, ext[k, 1], M, B, fc, fv, vs, Ts, n_sub)
        T_held, m = T, m_next
        x, xn = xn, x
    return Y, X, n1


#: the hash of every source compiled into :func:`_run` (``discrete``'s steps, the
#: kernels, their constants), part of its cache's stamp: after a change the cache misses
_KERNEL_DIGEST = check_cache([_run])


def _external(ref, disturbance, noise, t, compiled):
    """``[w_d, T_d, n_w, n_T]`` at each sample, from the Python-evaluated signals."""
    ext = np.zeros((t.shape[0], N_EXT))
    if compiled is None:
        ext[:, 0] = [ref(s)[0] for s in t]
    if disturbance is not None:
        ext[:, 1] = [disturbance(s) for s in t]
    if noise is not None:
        ext[:, 2:4] = np.array([noise(s) for s in t]).reshape(-1, 2)
    return ext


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
    memory = nl.nstates > 0
    m0 = float(nl.initial_state()[0]) if memory else 0.0
    T0 = float(lay.x0[lay.position("plant_T_held")])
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
    # (numba's Dispatcher.__call__ is typed with fewer parameters than _run has)
    comp = scenario.compensator
    slot = _slots(lay, names, "" if comp is None else comp.block_name + "_", s.delay)
    Y, X, n = _run(t, ext, ref_code, np.array(rp, dtype=float),  # type: ignore[call-arg]
                   xc0, cp, layout_, gains, *inv, plant, n_sub, a1, a2,
                   math.inf if change is None else float(change.time), m0, T0,
                   s.delay, s.w_quantum, s.T_quantum, slot, len(lay.state_labels))
    n_out = min(n, len(t))
    resp = ct.TimeResponseData(
        t[:n_out], Y[:, :n_out], X[:, :n_out], np.zeros((0, n_out)), params=None,
        issiso=False, output_labels=list(LOOP_OUTPUTS), input_labels=lay.input_labels,
        state_labels=lay.state_labels, sysname=lay.name,
        title="Input/output response for " + lay.name, transpose=False, return_x=False,
        squeeze=None,
    )
    if n < len(t):  # stopped at sample n: a state left the limits (or the numbers)
        raise SimulationError(mode, float(t[n]), DIVERGED)
    check_sampled_response(resp, mode)
    return resp


def _slots(lay, ctrl_names, comp_prefix, delay) -> np.ndarray:
    """Where each state of the compiled loop goes among the interconnection's states.

    The controller's states (``xi``, ``z``, the compensator's), the delay line's,
    then the plant's ``w``, ``T_held`` and ``m``: their rows in ``lay`` (the order of
    :func:`pwlcomp.loops.layout.state_layout`; ``-1`` for an absent ``m``).
    """
    prefix = {"xi": "pi_", "z": "filter_", **{n: "observer_" for n in OBSERVER_STATES}}
    names = [prefix.get(n, comp_prefix) + n for n in ctrl_names]
    names += [f"delay_u[{i}]" for i in range(delay)] + ["plant_w", "plant_T_held", "plant_m"]
    slot = np.array([lay.position(n) for n in names], dtype=np.int64)
    if (slot[:-1] < 0).any() or len(set(slot.tolist())) != len(slot):  # pragma: no cover
        raise AssertionError(f"the compiled loop's states do not match {lay.state_labels}")
    return slot
