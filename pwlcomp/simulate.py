"""Simulation of a closed loop and the metrics that compare runs.

Solver choice (measured on a 2-core machine, 20 s of the paper's nn loop):
the compensator's robustifying term ``v2`` acts like a sliding-mode law whose
``tanh(T̃/δ)`` with ``δ = 0.01`` gives the ``u_hat`` dynamics a time constant
of about 1e-4 s while the plant's is 1.6e-2 s and the PI loop's about 1 s. The
problem is stiff: RK45 needs ~10⁵ steps (about 150 s through the block
diagram), while LSODA switches to a BDF method and needs a few thousand. LSODA
is therefore the default; ``method=`` takes any ``solve_ivp`` method.

Reliability (README, "Reliability"). :func:`simulate` never hands back a run
that it knows to be wrong:

* every value of a Python reference or disturbance is checked as it is used
  (a real, finite number within :data:`SIGNAL_LIMIT`), and anything such a
  callable raises mid-run becomes a :class:`SimulationError` naming the mode,
  the time and the callable;
* a state that reaches :data:`DIVERGENCE_LIMIT`, a solver failure, a
  non-finite state and a run that exhausts its step budget (``max_steps``: a
  chattering or absurdly stiff loop would otherwise run for hours) all raise
  :class:`SimulationError`;
* a run that finishes but whose velocity leaves :data:`BOUND_FACTOR` times the
  largest ``|w|`` the *linear* PI loop could produce for the same reference,
  disturbance and noise (:func:`linear_bound`) is flagged with an
  :class:`UnboundedRunWarning` (``on_unbounded="warn"``, the default) or
  refused (``on_unbounded="raise"``). This is what catches the compensator
  without its robustifying term (``CompensatorParams(use_robust=False)``)
  running away slowly, without ever reaching the divergence stop.
"""

from __future__ import annotations

import cmath
import functools
import math
import threading
import warnings

import control as ct
import numpy as np

from . import _validate as _v
from .loop import check_mode, closed_loop
from .nonlinearity import Backlash
from .params import PaperConfig
from .references import Reference, Sine, Square, make_reference

__all__ = [
    "SimulationError",
    "PwlcompWarning",
    "UnboundedRunWarning",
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
    "linear_bound",
    "l1_norm",
    "BOUND_FACTOR",
    "BOUND_FLOOR",
    "SIGNAL_LIMIT",
    "MAX_SAMPLES",
    "MAX_BREAKS",
    "STEPS_PER_SECOND",
    "SOLVE_IVP_METHODS",
    "ON_UNBOUNDED",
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
#: a reference or disturbance value beyond this is refused: the divergence stop
#: ends any sensible run long before, and values near the float range make
#: LSODA's error norm overflow, after which it loops at t = 0 for ever
SIGNAL_LIMIT = 1e12
#: max |w| beyond BOUND_FACTOR x linear_bound(...) (+ BOUND_FLOOR) flags a run as
#: unbounded. Measured (README, "Reliability"): 244 healthy runs (every mode, the
#: paper's and tutorial 03's loops, dead zone, saturation, backlash, friction,
#: feedforward, the three faults, 20 random actuators, the full design over the
#: weak-spot map) peak at 1.00 x the bound; the no-v2 runaways of the map reach
#: 3.4 to 500 x at 20 s, while no-v2 runs that do no worse than PI alone stay
#: below 1.24 x. 3 leaves a threefold margin on the healthy side.
BOUND_FACTOR = 3.0
#: absolute floor (rad/s) of that limit, for runs whose inputs are all zero
BOUND_FLOOR = 1e-6
#: most output samples a run may ask for (61 states x 1e6 samples = 0.5 GB)
MAX_SAMPLES = 1_000_000
#: most jumps (square-wave edges, disturbance steps) in one run: the fused
#: backend integrates between jumps, about 1 ms of overhead each
MAX_BREAKS = 20_000
#: step budget per simulated second (and at least 5x this in all): healthy runs
#: take ~70 steps/s (4 300/s under sensor noise); a chattering loop (exact sign,
#: delta = 0) or an absurd gain takes millions and would otherwise run for hours
STEPS_PER_SECOND = 20_000
#: the methods of scipy.integrate.solve_ivp
SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: what simulate does with an unbounded run
ON_UNBOUNDED = ("warn", "raise", "ignore")


class SimulationError(RuntimeError):
    """The solver failed or the state left the finite numbers.

    Attributes ``mode``, ``t`` (time reached) and ``solver_message``.
    """

    def __init__(self, mode, t, solver_message):
        self.mode, self.t, self.solver_message = mode, t, solver_message
        super().__init__(
            f"simulation of mode {mode!r} failed at t = {t:.6g} s: {solver_message}"
        )


class PwlcompWarning(UserWarning):
    """Base class of pwlcomp's warnings."""


class UnboundedRunWarning(PwlcompWarning):
    """A run finished, but its velocity went far beyond what the loop can produce.

    See :func:`simulate` (``on_unbounded``) and :func:`linear_bound`.
    """


# --------------------------------------------------------------------------
# the terminal event of every run: divergence stop and step budget
# --------------------------------------------------------------------------
_RUN = threading.local()  # the budget of the run in progress in this thread


class _RunGuard:
    """Counts solver steps (``solve_ivp`` calls an event once per step) and
    stops the run once ``max_steps`` is exceeded, at a time between the last
    two steps, so that the event's root finding sees a clean sign change."""

    def __init__(self, max_steps: int):
        self.max_steps, self.steps = max_steps, 0
        self.t_prev, self.t_stop = 0.0, None

    def __call__(self, t, x):
        margin = DIVERGENCE_LIMIT - float(np.max(np.abs(x)))
        if self.t_stop is None:
            self.steps += 1
            if self.steps <= self.max_steps:
                self.t_prev = t
                return margin
            self.t_stop = self.t_prev + 0.5 * (t - self.t_prev)
        return min(margin, self.t_stop - t)


def divergence_event(t, x):
    """Terminal ``solve_ivp`` event: crosses zero when ``max|x|`` reaches the limit.

    Inside :func:`simulate` it also stops the run when its step budget
    (``max_steps``) is spent; both backends pass this same event.
    """
    guard = getattr(_RUN, "guard", None)
    if guard is not None:
        return guard(t, x)
    return DIVERGENCE_LIMIT - np.max(np.abs(x))


divergence_event.terminal = True


# --------------------------------------------------------------------------
# Python callables inside the loop: every value checked, every failure named
# --------------------------------------------------------------------------
class _Watched:
    """Shared part of the guarded callables: the mode, the last time asked for."""

    def __init__(self, inner, mode, label):
        self.inner, self.mode, self.label = inner, mode, label
        self.t_last = 0.0
        self.checking = False  # True before the run: raise ValueError, not SimulationError

    def _fail(self, t, problem, exc_type=ValueError, cause=None):
        if self.checking:
            raise exc_type(problem) from cause
        raise SimulationError(self.mode, t, problem) from cause

    def _call(self, t):
        self.t_last = t
        try:
            return self.inner(t)
        except Exception as exc:  # noqa: BLE001 - any failure of user code is named
            kind = exc.__class__ if isinstance(exc, (TypeError, ValueError)) else ValueError
            text = str(exc)
            if not (kind is exc.__class__ and text.startswith(f"{self.label}(")):
                text = f"{self.label}({t!r}) raised {exc.__class__.__name__}: {text}"
            self._fail(t, text, kind, exc)

    def _check(self, t, name, v, limit=SIGNAL_LIMIT):
        f = _v.real_or_none(v)
        if f is None:
            self._fail(t, f"{name} must be a real number, got {v!r}", TypeError)
        if not math.isfinite(f):
            self._fail(t, f"{name} must be finite, got {v!r}")
        if limit is not None and abs(f) > limit:
            self._fail(t, f"{name} must be within ±{limit:g}, got {v!r}")
        return f

    def breaks(self, t_end):
        breaks = getattr(self.inner, "breaks", None)
        return list(breaks(t_end)) if callable(breaks) else []


class _GuardedReference(_Watched, Reference):
    """A Python-evaluated reference (``kernel is None``) whose values are checked."""

    kernel = None

    def __init__(self, inner, mode):
        super().__init__(inner, mode, "reference")
        self.name = getattr(inner, "name", "custom")

    def __call__(self, t):
        out = self._call(t)
        try:
            w_d, dw_d = out
        except (TypeError, ValueError):
            self._fail(t, f"reference({t!r}) must return (w_d, dw_d), got {out!r}", TypeError)
        return (self._check(t, f"reference({t!r}) w_d", w_d),
                self._check(t, f"reference({t!r}) dw_d", dw_d, limit=None))


class _GuardedDisturbance(_Watched):
    """A disturbance ``t -> T_d`` whose values are checked."""

    def __init__(self, inner, mode):
        super().__init__(inner, mode, "disturbance")

    def __call__(self, t):
        return self._check(t, f"disturbance({t!r})", self._call(t))


def _guard_inputs(ref, disturbance, mode, t):
    """Wrap the Python-evaluated signals; try a callable reference before the run
    (at 0 and at every jump), so that it fails as a ValueError/TypeError up front."""
    watched = []
    if getattr(ref, "kernel", None) is None:
        ref = _GuardedReference(ref, mode)
        watched.append(ref)
    elif isinstance(ref, (Sine, Square)) and abs(ref.amplitude) > SIGNAL_LIMIT:
        raise ValueError(f"{type(ref).__name__}.amplitude must be within ±{SIGNAL_LIMIT:g} "
                         f"for a simulation, got {ref.amplitude!r}")
    t_end = float(t[-1])
    if watched:  # a callable reference: bad values are bad input (Value/TypeError)
        watched[0].checking = True
        try:
            for s in [0.0, *ref.breaks(t_end)]:
                ref(s)
        finally:
            watched[0].checking = False
    if disturbance is not None:  # checked as it is used: SimulationError at that time
        if not callable(disturbance):
            raise TypeError(f"disturbance must be callable t -> T_d, got {disturbance!r}")
        disturbance = _GuardedDisturbance(disturbance, mode)
        watched.append(disturbance)
    n_breaks = _count_breaks(ref, t_end) + (
        len(disturbance.breaks(t_end)) if disturbance is not None else 0)
    if n_breaks > MAX_BREAKS:
        raise ValueError(f"the reference and disturbance jump {n_breaks} times in "
                         f"{t_end:g} s; at most {MAX_BREAKS} jumps per run")
    return ref, disturbance, watched


def _count_breaks(ref, t_end) -> int:
    if isinstance(ref, Square):  # without building the list (a tiny period is refused)
        return max(0, math.ceil(2.0 * t_end / ref.period) - 1)
    return len(ref.breaks(t_end))


def time_grid(duration, dt=DEFAULT_DT) -> np.ndarray:
    """The output grid ``0, dt, ..., duration`` (the same for every mode).

    Raises
    ------
    ValueError, TypeError
        For a non-positive or non-finite ``duration`` or ``dt``, ``dt >
        duration``, or more than :data:`MAX_SAMPLES` samples.
    """
    duration = _v.real("duration", duration, positive=True)
    dt = _v.real("dt", dt, positive=True)
    if dt > duration:
        raise ValueError(f"dt must be <= duration, got dt = {dt!r} > {duration!r}")
    n = max(1, int(round(duration / dt)))
    if n + 1 > MAX_SAMPLES:
        raise ValueError(
            f"duration / dt = {duration!r} / {dt!r} asks for {n + 1} output samples; at most "
            f"{MAX_SAMPLES} (use a larger dt or a shorter duration)")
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
    on_unbounded: str = "warn",
    max_steps: int | None = None,
):
    """Simulate one closed loop.

    Parameters
    ----------
    config : PaperConfig, optional
        All parameters; the paper's by default.
    mode : {'linear', 'pwl', 'inverse', 'nn'}
        The loop (see :func:`pwlcomp.closed_loop`).
    reference : 'sine', 'square', Reference or callable
        The desired velocity ``w_d(t)``. A callable's every value must be a
        finite real within :data:`SIGNAL_LIMIT`; it is tried at ``t = 0``
        before the run, and a bad value or an exception later is a
        :class:`SimulationError` at that time.
    duration : float
        Simulated time in seconds, > 0 (at most :data:`MAX_SAMPLES` samples).
    rtol, atol : float, optional
        Solver tolerances; :data:`DEFAULT_RTOL` / :data:`DEFAULT_ATOL`
        (``0 < rtol < 1``, ``atol > 0``).
    method : str
        ``solve_ivp`` method, one of :data:`SOLVE_IVP_METHODS` (LSODA by
        default, see the module docstring).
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
        Each value must be a finite real within :data:`SIGNAL_LIMIT`; a bad
        value or an exception is a :class:`SimulationError` at that time.
    noise : MeasurementNoise, optional
        Seeded sensor noise on ``w`` and ``T``.
    actuator_change : ActuatorChange, optional
        The actuator changes mid-run (wear).
    on_unbounded : {'warn', 'raise', 'ignore'}
        What to do with a run that finishes but whose ``max |w|`` exceeds
        ``BOUND_FACTOR * linear_bound(...) + BOUND_FLOOR``: the most the
        linear PI loop could produce for this reference, disturbance and noise,
        with the ideal actuator or with any single slope of the actuator.
        ``'warn'`` (default): an :class:`UnboundedRunWarning`; ``'raise'``: a
        :class:`SimulationError`; ``'ignore'``: nothing. Either way the
        response records ``bounded``, ``max_abs_w``, ``w_bound`` and ``w_limit``.
    max_steps : int, optional
        Solver step budget; by default :data:`STEPS_PER_SECOND` per simulated
        second (at least 5 times that). A run that needs more (a chattering or
        absurdly stiff loop) raises :class:`SimulationError`.

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, w_d, e, T_des, u, T`` (``resp.outputs["w"]``) and every
        named state, on :func:`time_grid`. Attributes ``mode`` and
        ``reference`` record the run; ``bounded`` (bool), ``max_abs_w``,
        ``w_bound`` (:func:`linear_bound`) and ``w_limit`` (the threshold; rad/s,
        ``inf`` when no bound applies) the bounded-ness check.

    Raises
    ------
    ValueError, TypeError
        For bad arguments (each names the parameter).
    SimulationError
        If the solver fails, a state becomes non-finite or reaches
        :data:`DIVERGENCE_LIMIT`, the step budget runs out, a Python reference
        or disturbance fails mid-run, or (``on_unbounded='raise'``) the run is
        unbounded. Its message names the mode, the time reached and the cause.

    Warns
    -----
    UnboundedRunWarning
        With ``on_unbounded='warn'``, for an unbounded run.

    Examples
    --------
    >>> resp = simulate(mode="linear", reference="sine", duration=1.0)
    >>> resp.outputs["w"].shape, resp.bounded
    ((101,), True)
    """
    cfg = PaperConfig() if config is None else config
    if not isinstance(cfg, PaperConfig):
        raise TypeError(f"config must be a PaperConfig, got {cfg!r}")
    check_mode(mode)
    ref = make_reference(reference)
    t = time_grid(duration, dt)
    rtol = DEFAULT_RTOL if rtol is None else _v.real("rtol", rtol, positive=True)
    if not rtol < 1:
        raise ValueError(f"rtol must be < 1, got {rtol!r}")
    atol = DEFAULT_ATOL if atol is None else _v.real("atol", atol, positive=True)
    max_step = _v.real("max_step", max_step, positive=True)
    if not isinstance(method, str):
        raise TypeError(f"method must be a solve_ivp method name, got {method!r}")
    if method not in SOLVE_IVP_METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(SOLVE_IVP_METHODS)}")
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; use one of {', '.join(BACKENDS)}")
    if not isinstance(on_unbounded, str) or on_unbounded not in ON_UNBOUNDED:
        raise ValueError(f"on_unbounded must be one of {', '.join(ON_UNBOUNDED)}, "
                         f"got {on_unbounded!r}")
    if max_steps is None:
        max_steps = int(STEPS_PER_SECOND * max(float(t[-1]), 5.0))
    else:
        max_steps = _v.integer("max_steps", max_steps, minimum=1)
    ref_run, dist_run, watched = _guard_inputs(ref, disturbance, mode, t)

    outer = getattr(_RUN, "guard", None)  # a simulate called from inside a callable
    _RUN.guard = _RunGuard(max_steps)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if backend == "fused":
                from .fused import simulate_fused  # noqa: PLC0415 - optional, heavier import

                resp = simulate_fused(cfg, mode, ref_run, t, rtol=rtol, atol=atol,
                                      method=method, max_step=max_step,
                                      disturbance=dist_run, noise=noise,
                                      actuator_change=actuator_change)
            else:
                resp = _simulate_blocks(cfg, mode, ref_run, t, rtol, atol, method, max_step,
                                        dist_run, noise, actuator_change)
    except SimulationError as exc:
        t_fail = exc.t
        if math.isnan(t_fail) and watched:  # raised inside a callable: say when
            t_fail = max(w.t_last for w in watched)
        # the solver's own complaints (LSODA warns before it fails) belong to the error
        notes = list(dict.fromkeys(" ".join(str(w.message).split()) for w in caught
                                   if issubclass(w.category, UserWarning)))
        message = exc.solver_message + "".join(f"; solver warning: {n}" for n in notes)
        raise SimulationError(exc.mode, t_fail, message) from exc
    finally:
        _RUN.guard = outer
    for w in caught:  # a successful run: pass the warnings on, through the usual filters
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    resp.mode = mode
    resp.reference = ref.name
    _check_bounded(resp, cfg, mode, ref_run, dist_run, noise, actuator_change, on_unbounded)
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
    except SimulationError:
        raise
    except (ValueError, TypeError, RuntimeError) as exc:  # raised inside a block
        guard = getattr(_RUN, "guard", None)  # the time of the last step it completed
        t_at = guard.t_prev if guard is not None else float("nan")
        message = str(exc)
        if "algebraic loop" in message:  # python-control's word for a NaN signal
            message = (f"a signal became non-finite (python-control: {message}); check the "
                       "actuator model and the parameters' magnitudes")
        raise SimulationError(mode, t_at, message) from exc
    check_response(resp, mode, t)
    return resp


def check_response(resp, mode, t) -> None:
    """Raise :class:`SimulationError` for a failed, diverged, stopped or non-finite run."""
    reached = float(resp.time[-1]) if len(resp.time) else 0.0
    states = np.asarray(resp.states)
    if len(resp.time) and states.size and np.max(np.abs(states[..., -1])) >= 0.5 * DIVERGENCE_LIMIT:
        raise SimulationError(mode, reached, f"diverged: a state reached ±{DIVERGENCE_LIMIT:g}")
    guard = getattr(_RUN, "guard", None)
    if guard is not None and guard.t_stop is not None:
        raise SimulationError(
            mode, guard.t_stop,
            f"gave up after {guard.max_steps} solver steps (max_steps): the loop is "
            "chattering or far too stiff (an exact sign, delta = 0, or an extreme gain?)")
    if not resp.success or len(resp.time) != len(t):
        raise SimulationError(
            mode, reached,
            (resp.message or "solver stopped early") + " (a very stiff or badly scaled loop: "
            "check the parameters' magnitudes; method='Radau' or 'BDF' may get through)")
    bad = ~np.isfinite(resp.states).all(axis=0) | ~np.isfinite(resp.outputs).all(axis=0)
    if bad.any():
        i = int(np.argmax(bad))
        raise SimulationError(mode, float(resp.time[i]), "state or output is not finite")


# --------------------------------------------------------------------------
# bounded-ness: what the linear loop could produce for the same inputs
# --------------------------------------------------------------------------
def l1_norm(num, den) -> float:
    """``∫₀^∞ |h(t)| dt`` of ``H(s) = (b1 s + b0) / (a2 s² + a1 s + a0)``, exactly.

    ``num = (b1, b0)``, ``den = (a2, a1, a0)`` with ``a2 > 0`` (``a0 = 0`` with
    ``b0 = 0`` is the first-order ``b1 / (a2 s + a1)``). The L1 norm of the
    impulse response is the largest peak ``|y|`` that an input bounded by 1 can
    drive, so ``l1_norm * max|input|`` bounds the output of the linear system.
    Returns ``inf`` for an unstable or marginally stable ``H``.

    Examples
    --------
    >>> round(l1_norm((0.0, 2.0), (1.0, 3.0, 2.0)), 12)   # 2/((s+1)(s+2)) >= 0: H(0)
    1.0
    """
    b1, b0 = map(float, num)
    a2, a1, a0 = map(float, den)
    if not a2 > 0:
        raise ValueError(f"den[0] must be > 0, got {a2!r}")
    if a0 == 0.0:
        if b0 != 0.0:
            return math.inf  # an integrator
        return abs(b1) / a1 if a1 > 0 else math.inf
    if not (a1 > 0 and a0 > 0):
        return math.inf
    disc = a1 * a1 - 4.0 * a2 * a0
    scale = a1 / (2.0 * a2)
    if disc < 0:  # complex poles s = sig ± j om
        sig, om = -scale, math.sqrt(-disc) / (2.0 * a2)
        p = complex(sig, om)
        r = (b1 * p + b0) / (a2 * (p - p.conjugate()))
        amp, phi = 2.0 * abs(r), cmath.phase(r)   # h = amp e^{sig t} cos(om t + phi)

        def F(a, b):  # ∫_a^b h
            def g(x):
                return math.exp(sig * x) * (sig * math.cos(om * x + phi)
                                            + om * math.sin(om * x + phi))
            return amp * (g(b) - g(a)) / (sig * sig + om * om)

        t0 = ((math.pi / 2 - phi) % math.pi) / om  # first zero of the cosine
        half = math.pi / om
        q = math.exp(sig * half)                  # each half-period shrinks by q
        return abs(F(0.0, t0)) + abs(F(t0, t0 + half)) / (1.0 - q)
    root = math.sqrt(disc) / (2.0 * a2)
    if root <= 1e-6 * scale:  # a double pole p: h = (c0 + c1 t) e^{pt}
        p = -scale
        c0, c1 = b1 / a2, (b1 * p + b0) / a2

        def F(a, b):
            def g(x):
                return 0.0 if math.isinf(x) else math.exp(p * x) * ((c0 + c1 * x) / p
                                                                     - c1 / (p * p))
            return g(b) - g(a)

        ts = -c0 / c1 if c1 != 0 else -1.0
    else:  # two real poles: h = r1 e^{p1 t} + r2 e^{p2 t}
        p1, p2 = -scale - root, -scale + root
        r1 = (b1 * p1 + b0) / (a2 * (p1 - p2))
        r2 = (b1 * p2 + b0) / (a2 * (p2 - p1))

        def F(a, b):
            def g(x):
                return 0.0 if math.isinf(x) else (r1 * math.exp(p1 * x) / p1
                                                  + r2 * math.exp(p2 * x) / p2)
            return g(b) - g(a)

        ts = (math.log(-r2 / r1) / (p1 - p2)) if r1 != 0 and r2 / r1 < 0 else -1.0
    if ts > 0:  # h changes sign once, at ts
        return abs(F(0.0, ts)) + abs(F(ts, math.inf))
    return abs(F(0.0, math.inf))


@functools.lru_cache(maxsize=4096)
def _loop_l1(M, B, Kp, Ki, m):
    """L1 norms of the linear PI loop with actuator gain ``m``: ``w_d -> w`` and
    a torque at the plant input ``-> w``."""
    den = (M, B + m * Kp, m * Ki)
    return l1_norm((m * Kp, m * Ki), den), l1_norm((1.0, 0.0), den)


def _slopes(nl) -> list[float]:
    if isinstance(nl, Backlash):
        return [nl.slope]
    arrays = getattr(nl, "kernel_arrays", None)
    return [float(m) for m in arrays()[2]] if callable(arrays) else [math.nan]


def linear_bound(config: PaperConfig, w_d_max: float, *, torque_max: float = 0.0,
                 demand_max: float = 0.0, actuators=(), ideal_only: bool = False) -> float:
    """The largest ``|w|`` the linear PI loop can produce for inputs of these sizes.

    For the ideal actuator (gain 1) and for every slope ``m`` of the config's
    actuator (and of ``actuators``), the loop ``M ẇ + (B + F_v) w = m T_des +
    d``, ``T_des = Kp e + Ki ∫e`` is linear; its peak ``|w|`` is at most
    ``‖H_m‖₁ · w_d_max + ‖G_m‖₁ · (torque_max + m · demand_max)`` where
    ``H_m: w_d → w`` and ``G_m``: plant-input torque ``→ w`` (:func:`l1_norm`).
    The maximum over the slopes is returned. A nonlinear loop whose slopes stay
    in that set is not bound by it in theory, but a healthy one stays close
    (README, "Reliability"), which is what :func:`simulate`'s check uses.

    Parameters
    ----------
    config : PaperConfig
    w_d_max : float
        ``max |w_d|`` plus ``max |n_w|`` (sensor noise enters with ``w_d``).
    torque_max : float
        Bound on torques at the plant input: ``|T_d|``, Coulomb friction,
        ``|n_T|``, a backlash's initial output.
    demand_max : float
        Bound on torques added to ``T_des`` (feedforward ``f̂``, ``v1``).
    actuators : sequence of Nonlinearity
        More actuators whose slopes count (an :class:`ActuatorChange`).
    ideal_only : bool
        Only the ideal actuator (mode ``'linear'``).

    Returns
    -------
    float
        ``inf`` if some slope leaves the linear loop unstable or undamped.

    Examples
    --------
    >>> from pwlcomp import PaperConfig
    >>> round(linear_bound(PaperConfig(), 1.0), 3)
    1.0
    """
    p, pi = config.plant, config.pi
    B = p.B + (p.friction.viscous if p.friction is not None else 0.0)
    slopes = {1.0}
    if not ideal_only:
        for a in (config.actuator, *actuators):
            slopes.update(_slopes(a))
    worst = 0.0
    for m in slopes:
        if not math.isfinite(m):
            return math.inf
        h, g = _loop_l1(p.M, B, pi.Kp, pi.Ki, m)
        worst = max(worst, h * w_d_max + g * (torque_max + m * demand_max))
    return worst


def _check_bounded(resp, cfg, mode, ref, disturbance, noise, change, on_unbounded):
    """Attach ``bounded``, ``max_abs_w``, ``w_limit``; warn or raise per ``on_unbounded``."""
    t = np.asarray(resp.time, dtype=float)
    w = np.abs(np.asarray(resp.outputs["w"], dtype=float))
    w_d_max = float(np.max(np.abs(np.asarray(resp.outputs["w_d"], dtype=float))))
    torque = 0.0
    if disturbance is not None:
        points = np.unique(np.concatenate([t, disturbance.breaks(float(t[-1]))]))
        torque += max(abs(disturbance(s)) for s in points)
    if noise is not None:
        n = np.abs(np.array([noise(s) for s in t]))
        w_d_max += float(n[:, 0].max())
        torque += float(n[:, 1].max())
    fr = cfg.plant.friction
    if fr is not None:
        torque += fr.coulomb
    if isinstance(cfg.actuator, Backlash):
        torque += abs(cfg.actuator.initial_output)
    demand = cfg.pi.robust_gain
    if cfg.pi.feedforward:
        Bf = cfg.plant.B + (fr.viscous if fr is not None else 0.0)
        Fc = fr.coulomb if fr is not None else 0.0
        demand += max(cfg.plant.M * abs(dwd) + Bf * abs(wd) + Fc
                      for wd, dwd in (ref(s) for s in t))
    # mode linear has the ideal actuator only (a change does not reach it)
    bound = linear_bound(cfg, w_d_max, torque_max=torque, demand_max=demand,
                         actuators=() if change is None else (change.actuator,),
                         ideal_only=mode == "linear")
    limit = BOUND_FACTOR * bound + BOUND_FLOOR
    i = int(np.argmax(w))
    resp.max_abs_w, resp.w_bound, resp.w_limit = float(w[i]), float(bound), float(limit)
    resp.bounded = bool(w[i] <= limit)
    if resp.bounded or on_unbounded == "ignore":
        return
    msg = (f"unbounded run: max |w| = {w[i]:.4g} rad/s at t = {t[i]:.4g} s is more than "
           f"{BOUND_FACTOR:g} x {bound:.4g} rad/s, the most the linear PI loop could produce "
           "for this reference, disturbance and noise")
    comp = cfg.compensator
    if mode == "nn" and not comp.use_robust:
        msg += (f"; the compensator without v2 (use_robust=False, K_b = {comp.Kb:g}) is known "
                "to run away (README, 'Reliability'): keep v2 or raise K_b")
    if on_unbounded == "raise":
        raise SimulationError(mode, float(t[i]), msg)
    warnings.warn(f"mode {mode!r}: {msg}", UnboundedRunWarning, stacklevel=3)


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
    TypeError
        If ``resp`` or ``baseline`` is not a time response.
    ValueError
        If the baseline's time grid differs or no sample is left.
    """
    _check_response_like("resp", resp)
    if baseline is not None:
        _check_response_like("baseline", baseline)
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


def _check_response_like(name, obj):
    if not (hasattr(obj, "time") and hasattr(obj, "outputs")):
        raise TypeError(f"{name} must be a TimeResponseData from pwlcomp.simulate, got {obj!r}")


def _rms(x) -> float:
    return float(math.sqrt(float(np.mean(np.square(x)))))


