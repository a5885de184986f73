"""Simulation of a closed loop and the metrics that compare runs.

Solver choice (measured on a 2-core machine, 20 s of the paper's nn loop):
the compensator's robustifying term ``v2`` acts like a sliding-mode law whose
``tanh(T̃/δ)`` with ``δ = 0.01`` gives the ``u_hat`` dynamics a time constant
of about 1e-4 s while the plant's is 1.6e-2 s and the PI loop's about 1 s. The
problem is stiff: RK45 needs ~10⁵ steps (about 150 s through the block
diagram), while LSODA switches to a BDF method and needs a few thousand. LSODA
is therefore the default; ``method=`` takes any ``solve_ivp`` method.
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np

from . import _validate as _v
from .loop import check_mode, closed_loop
from .params import PaperConfig
from .references import make_reference

__all__ = [
    "SimulationError",
    "simulate",
    "metrics",
    "time_grid",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_DT",
    "DEFAULT_MAX_STEP",
    "BACKENDS",
    "DIVERGENCE_LIMIT",
    "divergence_event",
    "check_response",
]

#: default relative tolerance: tight enough that the integration error in w
#: (about 1e-5 here) is far below the 1e-3 at which results are compared
DEFAULT_RTOL = 1e-6
#: default absolute tolerance (the smallest states, filter_z and W, are ~1e-3)
DEFAULT_ATOL = 1e-8
#: spacing of the output time grid (s)
DEFAULT_DT = 0.01
#: largest solver step (s): no reference feature can be stepped over
DEFAULT_MAX_STEP = 0.05
BACKENDS = ("blocks", "fused")
#: a run whose state leaves [-DIVERGENCE_LIMIT, DIVERGENCE_LIMIT] is stopped as diverged
DIVERGENCE_LIMIT = 1e6


def divergence_event(t, x):
    """Terminal ``solve_ivp`` event: crosses zero when ``max|x|`` reaches the limit."""
    return DIVERGENCE_LIMIT - np.max(np.abs(x))


divergence_event.terminal = True


class SimulationError(RuntimeError):
    """The solver failed or the state left the finite numbers.

    Attributes ``mode``, ``t`` (time reached) and ``solver_message``.
    """

    def __init__(self, mode, t, solver_message):
        self.mode, self.t, self.solver_message = mode, t, solver_message
        super().__init__(
            f"simulation of mode {mode!r} failed at t = {t:.6g} s: {solver_message}"
        )


def time_grid(duration, dt=DEFAULT_DT) -> np.ndarray:
    """The output grid ``0, dt, ..., duration`` (the same for every mode)."""
    duration = _v.real("duration", duration, positive=True)
    dt = _v.real("dt", dt, positive=True)
    if dt > duration:
        raise ValueError(f"dt must be <= duration, got dt = {dt!r} > {duration!r}")
    n = max(1, int(round(duration / dt)))
    return np.linspace(0.0, duration, n + 1)


def simulate(
    config: PaperConfig | None = None,
    mode: str = "nn",
    reference="sine",
    duration: float = 20.0,
    *,
    rtol: float | None = None,
    atol: float | None = None,
    method: str = "LSODA",
    dt: float = DEFAULT_DT,
    max_step: float = DEFAULT_MAX_STEP,
    backend: str = "fused",
    disturbance=None,
    noise=None,
    actuator_change=None,
):
    """Simulate one closed loop.

    Parameters
    ----------
    config : PaperConfig, optional
        All parameters; the paper's by default.
    mode : {'linear', 'pwl', 'inverse', 'nn'}
        The loop (see :func:`pwlcomp.closed_loop`).
    reference : 'sine', 'square', Reference or callable
        The desired velocity ``w_d(t)``.
    duration : float
        Simulated time in seconds, > 0.
    rtol, atol : float, optional
        Solver tolerances; :data:`DEFAULT_RTOL` / :data:`DEFAULT_ATOL`.
    method : str
        ``solve_ivp`` method (LSODA by default, see the module docstring).
    dt : float
        Output grid spacing (s).
    max_step : float
        Largest solver step (s).
    backend : {'fused', 'blocks'}
        ``'fused'`` (default): the same loop as one numba-compiled right-hand
        side (:mod:`pwlcomp.fused`), about 50 times faster on the nn loop; the
        first call ever compiles it (seconds, then cached on disk).
        ``'blocks'``: the python-control interconnection, integrated by
        ``control.input_output_response``.
    disturbance : callable, optional
        Load disturbance ``t -> T_d`` (e.g. :class:`pwlcomp.StepDisturbance`).
    noise : MeasurementNoise, optional
        Seeded sensor noise on ``w`` and ``T``.
    actuator_change : ActuatorChange, optional
        The actuator changes mid-run (wear).

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, w_d, e, T_des, u, T`` (``resp.outputs["w"]``) and every
        named state, on :func:`time_grid`. Attributes ``mode`` and
        ``reference`` record the run.

    Raises
    ------
    ValueError, TypeError
        For bad arguments (each names the parameter).
    SimulationError
        If the solver fails or a state becomes non-finite.

    Examples
    --------
    >>> resp = simulate(mode="linear", reference="sine", duration=1.0)
    >>> resp.outputs["w"].shape
    (101,)
    """
    cfg = PaperConfig() if config is None else config
    if not isinstance(cfg, PaperConfig):
        raise TypeError(f"config must be a PaperConfig, got {cfg!r}")
    check_mode(mode)
    ref = make_reference(reference)
    t = time_grid(duration, dt)
    rtol = DEFAULT_RTOL if rtol is None else _v.real("rtol", rtol, positive=True)
    atol = DEFAULT_ATOL if atol is None else _v.real("atol", atol, positive=True)
    max_step = _v.real("max_step", max_step, positive=True)
    if not isinstance(method, str):
        raise TypeError(f"method must be a solve_ivp method name, got {method!r}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; use one of {', '.join(BACKENDS)}")
    if backend == "fused":
        from .fused import simulate_fused  # noqa: PLC0415 - optional, heavier import

        resp = simulate_fused(cfg, mode, ref, t, rtol=rtol, atol=atol, method=method,
                              max_step=max_step, disturbance=disturbance, noise=noise,
                              actuator_change=actuator_change)
    else:
        resp = _simulate_blocks(cfg, mode, ref, t, rtol, atol, method, max_step,
                                disturbance, noise, actuator_change)
    resp.mode = mode
    resp.reference = ref.name
    return resp


def _simulate_blocks(cfg, mode, ref, t, rtol, atol, method, max_step, disturbance,
                     noise=None, actuator_change=None):
    sys = closed_loop(cfg, mode, ref, disturbance=disturbance, noise=noise,
                      actuator_change=actuator_change)
    kwargs = {"rtol": rtol, "atol": atol, "max_step": max_step,
              "events": divergence_event}
    try:
        with warnings.catch_warnings():
            # solve_ivp warns (and keeps going) on some failures; we check below
            warnings.simplefilter("ignore", RuntimeWarning)
            resp = ct.input_output_response(
                sys, t, 0, sys.x0, solve_ivp_method=method,
                solve_ivp_kwargs=kwargs, ignore_errors=True,
            )
    except (ValueError, TypeError) as exc:  # raised inside a block
        raise SimulationError(mode, float("nan"), str(exc)) from exc
    check_response(resp, mode, t)
    return resp


def check_response(resp, mode, t) -> None:
    """Raise :class:`SimulationError` for a failed or non-finite run."""
    reached = float(resp.time[-1]) if len(resp.time) else 0.0
    states = np.asarray(resp.states)
    if len(resp.time) and states.size and np.max(np.abs(states[..., -1])) >= 0.5 * DIVERGENCE_LIMIT:
        raise SimulationError(mode, reached, f"diverged: a state reached ±{DIVERGENCE_LIMIT:g}")
    if not resp.success or len(resp.time) != len(t):
        raise SimulationError(mode, reached, resp.message or "solver stopped early")
    bad = ~np.isfinite(resp.states).all(axis=0) | ~np.isfinite(resp.outputs).all(axis=0)
    if bad.any():
        i = int(np.argmax(bad))
        raise SimulationError(mode, float(resp.time[i]), "state or output is not finite")


def _signal(resp, name):
    try:
        return np.asarray(resp.outputs[name], dtype=float)
    except (KeyError, ValueError, IndexError) as exc:
        raise ValueError(f"response has no output {name!r}") from exc


def metrics(resp, baseline=None, *, t_min: float | None = None) -> dict:
    """Tracking figures of a run, and its deviation from a baseline run.

    Parameters
    ----------
    resp : TimeResponseData
        A run from :func:`simulate`.
    baseline : TimeResponseData, optional
        Normally mode ``"linear"`` with the same reference and time grid.
    t_min : float, optional
        Only samples with ``t >= t_min`` count (e.g. the last half of a run).

    Returns
    -------
    dict
        ``rms_error`` and ``max_error`` of ``e = w_d - w``; with a baseline
        also ``rms_deviation``, ``max_deviation`` (of ``w``) and
        ``rms_actuator_deviation`` (of ``T``), all floats.

    Raises
    ------
    ValueError
        If the baseline's time grid differs or no sample is left.
    """
    t = np.asarray(resp.time, dtype=float)
    keep = np.ones_like(t, dtype=bool)
    if t_min is not None:
        t_min = _v.real("t_min", t_min)
        keep = t >= t_min
        if not keep.any():
            raise ValueError(f"t_min = {t_min!r} leaves no sample (run ends at {t[-1]})")
    e = _signal(resp, "e")[keep]
    out = {
        "rms_error": _rms(e),
        "max_error": float(np.max(np.abs(e))),
    }
    if baseline is not None:
        tb = np.asarray(baseline.time, dtype=float)
        if tb.shape != t.shape or not np.allclose(tb, t, rtol=0, atol=1e-12):
            raise ValueError("baseline must be on the same time grid as resp")
        dw = (_signal(resp, "w") - _signal(baseline, "w"))[keep]
        dT = (_signal(resp, "T") - _signal(baseline, "T"))[keep]
        out.update(
            rms_deviation=_rms(dw),
            max_deviation=float(np.max(np.abs(dw))),
            rms_actuator_deviation=_rms(dT),
        )
    return out


def _rms(x) -> float:
    return float(math.sqrt(float(np.mean(np.square(x)))))


