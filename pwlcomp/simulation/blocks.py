"""The ``"blocks"`` backends: the python-control interconnections, run by python-control.

The continuous loop (:func:`pwlcomp.closed_loop`) is integrated by
``control.input_output_response``; the sampled loop
(:func:`pwlcomp.loops.sampled.sampled_loop`) is stepped by it, in chunks, so
that a diverging run stops at the sample where it left the limits.
"""

from __future__ import annotations

import warnings

import control as ct
import numpy as np

from ..errors import SimulationError
from ..loops import continuous, sampled
from ..loops.scenario import Scenario
from .guard import (
    DIVERGED,
    DIVERGENCE_LIMIT,
    RunGuard,
    Solver,
    check_response,
    check_sampled_response,
)

__all__ = ["simulate_blocks", "simulate_sampled_blocks", "CHUNK"]


def simulate_blocks(scenario: Scenario, solver: Solver, guard: RunGuard):
    """The continuous loop's diagram through ``control.input_output_response``.

    A runner of :data:`pwlcomp.simulation.backends.BACKENDS` (its rules).

    Parameters
    ----------
    scenario : Scenario
        A continuous loop, with its grid ``t``.
    solver : Solver
        Any ``solve_ivp`` method (``"auto"`` is LSODA here).
    guard : RunGuard
        The run's divergence stop and step budget (``solve_ivp``'s event).

    Returns
    -------
    control.TimeResponseData

    Raises
    ------
    SimulationError
        As :func:`~pwlcomp.simulation.guard.check_response`, or where a block
        raises (a non-finite signal).
    """
    mode, t = scenario.mode, scenario.grid
    sys = continuous.diagram(scenario)
    method = "LSODA" if solver.method == "auto" else solver.method
    kwargs = {"rtol": solver.rtol, "atol": solver.atol, "max_step": solver.max_step,
              "events": guard}
    try:
        with warnings.catch_warnings():
            # solve_ivp warns (and keeps going) on some failures; we check below
            warnings.simplefilter("ignore", RuntimeWarning)
            resp = ct.input_output_response(
                sys, t, 0, sys.x0, solve_ivp_method=method,
                solve_ivp_kwargs=kwargs, ignore_errors=True,
            )
    except SimulationError:
        raise
    except (ValueError, TypeError, RuntimeError) as exc:  # raised inside a block
        message = str(exc)
        if "algebraic loop" in message:  # python-control's word for a NaN signal
            message = (f"a signal became non-finite (python-control: {message}); check the "
                       "actuator model and the parameters' magnitudes")
        elif "vector is the wrong shape" in message:  # a solver that took no step at all
            message = (f"the solver ({method}) failed before its first step, so "
                       f"python-control had no response to build (its words: {message}) (a "
                       "very stiff or badly scaled loop: check the parameters' magnitudes; "
                       "method='Radau' or 'BDF' may get through, and the fused backend's "
                       "compiled BDF often does)")
        # the time of the last step the solver completed
        raise SimulationError(mode, guard.t_prev, message) from exc
    check_response(resp, mode, t, guard)
    return resp


def simulate_sampled_blocks(scenario: Scenario, solver: Solver, guard: RunGuard):
    """The ``"blocks"`` backend of a sampled loop: ``control.input_output_response``.

    A runner of :data:`pwlcomp.simulation.backends.BACKENDS` (its rules).

    Parameters
    ----------
    scenario : Scenario
        A sampled loop, with its sample instants ``t``
        (:func:`~pwlcomp.simulation.grid.sample_grid`).
    solver : Solver
        Unused: the sampled loop is exact between samples.
    guard : RunGuard
        Unused: every sample is checked against the limits instead.

    Returns
    -------
    control.TimeResponseData

    Raises
    ------
    SimulationError
        At the first sample where a state leaves ``±DIVERGENCE_LIMIT`` or an
        output is not finite (:func:`check_sampled_response`), or where
        ``control.input_output_response`` raises (a non-finite signal; a
        Python reference or disturbance that raises is reported the same
        way, with the message :data:`DIVERGED`).
    """
    mode, t = scenario.mode, scenario.grid
    sys = sampled.diagram(scenario)
    parts, x, k = [], np.array(sys.x0, dtype=float), 0
    while k < len(t) - 1:           # in chunks, so that a diverging run stops where it left
        seg = t[k:k + CHUNK + 1]    # the limits (as the fused loop does), before overflowing
        resp = _chunk(sys, seg, x, mode)
        if resp is None or not (np.abs(resp.states) < DIVERGENCE_LIMIT).all():
            resp = _single_steps(sys, seg, x, mode)      # find the sample, one at a time
        parts.append(resp)
        check_sampled_response(resp, mode)
        x, k = resp.states[:, -1], k + len(seg) - 1
    if not parts:                   # a one-sample run
        parts.append(_chunk(sys, t, x, mode))
    out = _joined(sys, parts)
    check_sampled_response(out, mode)
    return out


#: samples per call of control.input_output_response in the blocks backend
CHUNK = 500


def _chunk(sys, seg, x, mode):
    """``input_output_response`` over the samples ``seg`` from ``x``; None if it failed."""
    try:
        with np.errstate(all="ignore"):
            return ct.input_output_response(sys, seg, 0, x)
    except SimulationError:  # a Python reference or disturbance failed: its own message
        raise
    except (ValueError, TypeError, ArithmeticError, RuntimeError):  # a non-finite signal
        return None


def _single_steps(sys, seg, x, mode):
    """The samples of ``seg`` one at a time, up to the first beyond the limits."""
    parts = []
    for i in range(len(seg) - 1):
        r = _chunk(sys, seg[i:i + 2], x, mode)
        if r is None:
            raise SimulationError(mode, float(seg[i]), DIVERGED)
        parts.append(r)
        if not (np.abs(r.states) < DIVERGENCE_LIMIT).all():
            break
        x = r.states[:, -1]
    return _joined(sys, parts)


def _joined(sys, parts):
    """One response from chunks that share their boundary samples."""
    t = np.concatenate([parts[0].time] + [r.time[1:] for r in parts[1:]])
    X = np.hstack([parts[0].states] + [r.states[:, 1:] for r in parts[1:]])
    Y = np.hstack([parts[0].outputs] + [r.outputs[:, 1:] for r in parts[1:]])
    return ct.TimeResponseData(
        t, Y, X, np.zeros((0, len(t))), issiso=sys.issiso(), output_labels=sys.output_labels,
        input_labels=sys.input_labels, state_labels=sys.state_labels, sysname=sys.name,
        title="Input/output response for " + sys.name, transpose=False, return_x=False,
        squeeze=None)
