"""Simulation of a closed loop: :func:`simulate` and its output grid.

Solver choice (measured on a 2-core machine, 20 s of the paper's nn loop):
the compensator's robustifying term ``v2`` acts like a sliding-mode law whose
``tanh(T̃/δ)`` with ``δ = 0.01`` gives the ``u_hat`` dynamics a time constant
of about 1e-4 s while the plant's is 1.6e-2 s and the PI loop's about 1 s. The
problem is stiff: RK45 needs ~10⁵ steps (about 150 s through the block
diagram), while LSODA switches to a BDF method and needs a few thousand. The
default ``method="auto"`` is therefore an implicit one: the fused backend's
compiled variable-order BDF (:mod:`pwlcomp.simulation.fused.continuous`, no
step returns to Python), LSODA for the blocks; ``method=`` takes any
``solve_ivp`` method too.

:func:`simulate` checks its arguments once, into a
:class:`~pwlcomp.loops.scenario.Scenario` (with the grid), a
:class:`~pwlcomp.simulation.guard.Solver` and the run's
:class:`~pwlcomp.simulation.guard.RunGuard`, and hands them to the runner of
:data:`pwlcomp.simulation.backends.BACKENDS` for the loop's domain and the
``backend`` asked for: ``"fused"`` (the loop compiled by numba) or
``"blocks"`` (the python-control interconnection of
:func:`pwlcomp.closed_loop`, run by ``control.input_output_response``). Every
runner follows the same numbered rules (that module's docstring).

Reliability (:readme:`Reliability`). :func:`simulate` never hands back a run
that it knows to be wrong:

* every value of a Python reference or disturbance is checked as it is used
  (a real, finite number within :data:`SIGNAL_LIMIT`), and anything such a
  callable raises mid-run becomes a :class:`SimulationError` naming the mode,
  the time and the callable;
* a state that reaches :data:`~pwlcomp.simulation.guard.DIVERGENCE_LIMIT`, a solver
  failure, a non-finite state and a run that exhausts its step budget
  (``max_steps``: a chattering or absurdly stiff loop would otherwise run for
  hours) all raise :class:`SimulationError`;
* a run that finishes but whose velocity leaves
  :data:`~pwlcomp.analysis.bounds.BOUND_FACTOR` times the largest ``|w|`` the *linear*
  PI loop could produce for the same reference, disturbance and noise
  (:func:`~pwlcomp.analysis.bounds.linear_bound`) is flagged with an
  :class:`UnboundedRunWarning` (``on_unbounded="warn"``, the default) or
  refused (``on_unbounded="raise"``). This is what catches the compensator
  without its robustifying term (``CompensatorParams(use_robust=False)``)
  running away slowly, without ever reaching the divergence stop.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from .. import _validate as _v
from ..analysis.bounds import check_bounded, fastest_time_constant
from ..errors import OutputGridWarning, SimulationError, SlowRunWarning
from ..loops.modes import check_mode
from ..loops.scenario import Scenario
from ..params.paper import PaperConfig, as_config
from ..signals.references import (
    Reference,
    Sine,
    Square,
    breaks_of,
    compiled_kernel,
    make_reference,
)
from .backends import BACKENDS
from .grid import _grid
from .guard import (
    BACKEND_NAMES,
    DEFAULT_ATOL,
    DEFAULT_MAX_STEP,
    DEFAULT_RTOL,
    STEPS_PER_SECOND,
    RunGuard,
    Solver,
    check_method,
)

__all__ = [
    "simulate",
    "resolve_backend",
    "SIGNAL_LIMIT",
    "MAX_BREAKS",
    "ON_UNBOUNDED",
    "CALLS_PER_SECOND",
    "BLOCKS_NN_COST",
    "SLOW_RUN_SECONDS",
    "FAST_SCALE",
]

#: the smallest rtol (100 machine epsilons, as solve_ivp clamps it): below it the
#: compiled BDF's Newton tolerance passes 1 and the run fails as if the loop were stiff
_RTOL_MIN = 100 * float(np.finfo(float).eps)

#: a reference or disturbance value beyond this is refused: the divergence stop
#: ends any sensible run long before, and values near the float range make
#: LSODA's error norm overflow, after which it loops at t = 0 for ever
SIGNAL_LIMIT = 1e12
#: most jumps (square-wave edges, disturbance steps) in one run: the fused
#: backend integrates between jumps, about 1 ms of overhead each
MAX_BREAKS = 20_000
#: what simulate does with an unbounded run
ON_UNBOUNDED = ("warn", "raise", "ignore")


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
        t = float(t)  # a sample instant arrives as numpy.float64: name it plainly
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
        return breaks_of(self.inner, t_end)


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

    def values(self, t) -> np.ndarray:
        """The disturbance at every time of ``t``: one array call for pwlcomp's own
        signals (whose ``values`` is their ``__call__`` elementwise), else one checked
        call per time; a value out of range is named as a single call names it."""
        t = np.asarray(t, dtype=float)
        vectorised = getattr(self.inner, "values", None)
        if vectorised is not None:
            v = np.asarray(vectorised(t), dtype=float)
            if v.shape == t.shape and np.all(np.abs(v) <= SIGNAL_LIMIT):
                if t.size:
                    self.t_last = float(t[-1])
                return v
        return np.array([self(s) for s in t], dtype=float)


def _guard_inputs(ref, disturbance, mode, t):
    """Wrap the Python-evaluated signals; try a callable reference before the run
    (at 0 and at every jump), so that it fails as a ValueError/TypeError up front."""
    watched = []
    if compiled_kernel(ref) is None:  # (a malformed kernel is refused here)
        ref = _GuardedReference(ref, mode)
        watched.append(ref)
    elif isinstance(ref, (Sine, Square)) and abs(ref.amplitude) > SIGNAL_LIMIT:
        raise ValueError(f"{type(ref).__name__}.amplitude must be within ±{SIGNAL_LIMIT:g} "
                         f"for a simulation, got {ref.amplitude!r}")
    t_end = float(t[-1])
    if watched:  # a callable reference: bad values are bad input (Value/TypeError)
        watched[0].checking = True
        try:
            times = []
            for s in [0.0, *ref.breaks(t_end)][:3] + [0.0]:  # timed: what will a run cost?
                t0 = time.perf_counter()
                ref(s)
                times.append(time.perf_counter() - t0)
            ref.seconds_per_call = min(times)
            for s in ref.breaks(t_end)[2:]:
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


#: reference evaluations per simulated second, measured on 20 s runs of the paper's
#: loop with a Python reference (sin t, a square wave): fused ~250 (every mode);
#: blocks ~650 (linear), ~1 300 (pwl), ~7 000 (nn: its finite-difference Jacobian
#: evaluates the whole diagram once per state). For the cost said up front.
CALLS_PER_SECOND = {"fused": 250.0, "blocks": 1300.0, "blocks nn": 7000.0}
#: the blocks backend's nn loop, wall seconds per simulated second, by hidden nodes
#: (20 s sine runs, the project's 2-core machine): 8: 0.35, 16: 0.8, 32: 4.2, 48: 8.3
BLOCKS_NN_COST = ((8, 0.35), (16, 0.8), (32, 4.2), (48, 8.3))
#: a run expected to take longer than this (wall seconds) is announced up front
SLOW_RUN_SECONDS = 60.0


def _warn_cost(cfg, mode, backend, ref, t) -> None:
    """A :class:`SlowRunWarning` before a run that will take minutes, saying why."""
    duration = float(t[-1])
    reasons = []
    per_call = getattr(ref, "seconds_per_call", None)
    if per_call is not None:
        key = "blocks nn" if backend == "blocks" and mode == "nn" else backend
        calls = CALLS_PER_SECOND[key] * duration
        if per_call * calls > SLOW_RUN_SECONDS:
            reasons.append(f"the reference takes {per_call:.3g} s per call (timed before the "
                           f"run) and a {duration:g} s run of mode {mode!r} on the {backend} "
                           f"backend calls it about {calls:.3g} times: about "
                           f"{_minutes(per_call * calls)} (a pwlcomp.Sine/Square, or a "
                           "precomputed interpolation, is far cheaper)")
    if backend == "blocks" and mode == "nn" and not cfg.sampled:
        L = cfg.compensator.hidden
        nodes, cost = zip(*BLOCKS_NN_COST, strict=True)
        wall = float(np.interp(L, nodes, cost)) * duration
        if wall > SLOW_RUN_SECONDS:
            reasons.append(f"the blocks backend integrates the {7 * L + 5}-state nn loop "
                           f"(hidden = {L}) through python-control: about {_minutes(wall)} "
                           f"for {duration:g} s (the fused backend takes seconds)")
    for reason in reasons:
        warnings.warn(f"slow run ahead: {reason}", SlowRunWarning, stacklevel=3)


def _minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"


def _count_breaks(ref, t_end) -> int:
    if isinstance(ref, Square):  # without building the list (a tiny period is refused)
        return max(0, math.ceil(2.0 * t_end / ref.period) - 1)
    return len(ref.breaks(t_end))


def _warn_aliasing(ref, t) -> None:
    """An :class:`OutputGridWarning` for a built-in reference faster than the grid ``t``."""
    if len(t) < 2:
        return
    dt = float(t[1] - t[0])
    if isinstance(ref, Sine) and ref.frequency > math.pi / dt:
        problem = (f"Sine.frequency = {ref.frequency:g} rad/s is above the Nyquist frequency "
                   f"pi/dt = {math.pi / dt:.6g} rad/s of the output grid")
    elif isinstance(ref, Square) and 0.5 * ref.period < dt:
        problem = (f"Square.period = {ref.period:g} s has half-periods shorter than the "
                   "output grid's spacing")
    else:
        return
    warnings.warn(f"{problem} (dt = {dt:.6g} s): the reported w_d and every signal that "
                  "follows it are aliased; use a smaller dt (or sample time)",
                  OutputGridWarning, stacklevel=3)


def simulate(
    config: PaperConfig | None = None,
    mode: str = "nn",
    reference="sine",
    duration: float = 20.0,
    *,
    rtol: float | None = None,
    atol: float | None = None,
    method: str = "auto",
    dt: float | None = None,
    max_step: float = DEFAULT_MAX_STEP,
    backend: str = "fused",
    disturbance=None,
    noise=None,
    actuator_change=None,
    inverse_model=None,
    on_unbounded: str = "warn",
    max_steps: int | None = None,
    states: bool = True,
):
    """Simulate one closed loop.

    Parameters
    ----------
    config : PaperConfig, optional
        All parameters; the paper's by default.
    mode : str
        One of :data:`pwlcomp.MODES` (the paper's four and the two rivals).
        The loop (see :func:`pwlcomp.closed_loop`).
    reference : 'sine', 'square', Reference or callable
        The desired velocity ``w_d(t)``. A callable's every value must be a
        finite real within :data:`SIGNAL_LIMIT`; it is tried at ``t = 0``
        before the run, and a bad value or an exception later is a
        :class:`SimulationError` at that time.
    duration : float
        Simulated time in seconds, > 0 (at most
        :data:`~pwlcomp.simulation.grid.MAX_SAMPLES` samples).
    rtol, atol : float, optional
        Solver tolerances; :data:`~pwlcomp.simulation.guard.DEFAULT_RTOL` /
        :data:`~pwlcomp.simulation.guard.DEFAULT_ATOL` (``0 < rtol < 1``, ``atol > 0``).
    method : str
        Continuous loops only (a sampled loop refuses any but ``"auto"``, as it
        refuses ``rtol`` and ``atol``: it takes no solver).
        ``"auto"`` (default): the backend's own solver -- the fused backend's
        compiled BDF (:func:`pwlcomp.simulation.fused.continuous.simulate_fused`; LSODA through
        ``solve_ivp`` when a Python reference is in the loop), LSODA for the
        blocks (see the module docstring). Or a ``solve_ivp`` method, one of
        :data:`~pwlcomp.simulation.guard.SOLVE_IVP_METHODS`.
    dt : float, optional
        Output grid spacing (s); :data:`~pwlcomp.simulation.guard.DEFAULT_DT` by
        default (rounded so that the grid ends at ``duration``, see
        :func:`time_grid`). A sampled loop (``config.sampling`` set) is
        reported at its sample instants: ``dt`` must then be ``None`` or
        ``sampling.Ts``.
    max_step : float
        Largest solver step (s), :data:`~pwlcomp.simulation.guard.DEFAULT_MAX_STEP` by
        default.
    backend : {'fused', 'blocks'}
        ``'fused'`` (default): the same loop as one numba-compiled function
        (:mod:`pwlcomp.simulation.fused`), many times faster than the
        blocks (:readme:`Performance` measures both, and the compilation that
        ``pip install .`` does once for the machine).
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
    inverse_model : Nonlinearity, optional
        Mode ``"inverse"``: the assumed actuator model the fixed inverse
        inverts (e.g. one with a slope error); the true actuator by default.
    on_unbounded : {'warn', 'raise', 'ignore'}
        What to do with a run that finishes but whose ``max |w|`` exceeds
        :data:`~pwlcomp.analysis.bounds.BOUND_FACTOR` ``* linear_bound(...) +``
        :data:`~pwlcomp.analysis.bounds.BOUND_FLOOR`: the most the
        linear PI loop could produce for this reference, disturbance and noise,
        with the ideal actuator or with any single slope of the actuator.
        ``'warn'`` (default): an :class:`UnboundedRunWarning`; ``'raise'``: a
        :class:`SimulationError`; ``'ignore'``: nothing. Either way the
        response records ``bounded``, ``max_abs_w``, ``w_bound`` and ``w_limit``.
    max_steps : int, optional
        Solver step budget; by default
        :data:`~pwlcomp.simulation.guard.STEPS_PER_SECOND` per simulated second
        (at least 5 times that). A run that needs more (a chattering or absurdly
        stiff loop) raises :class:`SimulationError`.
    states : bool
        ``True`` (default): the response has every state of the loop.
        ``False``: the outputs only (``resp.states`` has no rows), with the same
        outputs and checks; a sampled loop on the fused backend then holds at most
        one reused 64 MB workspace of states at a time, not the run's (a 0.1 ms run of
        the nn loop has 100 MB of them).

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, w_d, e, T_des, u, T`` (``resp.outputs["w"]``) and every
        named state (none with ``states=False``), on :func:`time_grid`. Attributes ``mode`` and
        ``reference`` record the run; ``bounded`` (bool; ``None`` when the
        bound is unknown and the run not checked), ``max_abs_w``, ``w_bound``
        (:func:`linear_bound`) and ``w_limit`` (the threshold; rad/s, ``inf``
        when no bound applies) the bounded-ness check; ``jumps`` (the times the
        reference and the disturbance jump) and ``fast_time_constant`` (s,
        :func:`~pwlcomp.analysis.bounds.fastest_time_constant`; ``None`` for a
        sampled loop) what the grid must resolve (:func:`pwlcomp.metrics`). The loop has no
        inputs (``w_d`` is its output), so ``plot_inputs`` is False and
        ``resp.plot()`` draws the six outputs.

    Raises
    ------
    ValueError, TypeError
        For bad arguments (each names the parameter).
    SimulationError
        If the solver fails, a state becomes non-finite or reaches
        :data:`~pwlcomp.simulation.guard.DIVERGENCE_LIMIT`, the step budget runs
        out, a Python reference or disturbance fails mid-run, or
        (``on_unbounded='raise'``) the run is unbounded. Its message names the
        mode, the time reached and the cause.

    Warns
    -----
    UnboundedRunWarning
        With ``on_unbounded='warn'``, for an unbounded run.
    UncheckedRunWarning
        Unless ``on_unbounded='ignore'``, when the bound cannot be computed (a
        sampled loop whose impulse response decays over more than
        :data:`~pwlcomp.analysis.bounds.MAX_IMPULSE_SAMPLES` samples): the run
        is not checked (``bounded`` is ``None``).
    SlowRunWarning
        Before a run expected to take over :data:`SLOW_RUN_SECONDS` of wall
        time: a Python reference that is slow per call (timed on the calls made
        before the run, times the calls a run makes, :data:`CALLS_PER_SECOND`),
        or a large network on the blocks backend (:data:`BLOCKS_NN_COST`).
    OutputGridWarning
        When the output grid cannot show the run as asked: an explicit ``dt``
        that does not divide ``duration`` (the spacing used is said, see
        :func:`time_grid`), or a :class:`~pwlcomp.Sine` above the grid's
        Nyquist frequency ``π/dt`` / a :class:`~pwlcomp.Square` whose
        half-period is shorter than ``dt`` (or ``sampling.Ts``): aliased.

    Examples
    --------
    >>> resp = simulate(mode="linear", reference="sine", duration=1.0)
    >>> resp.outputs["w"].shape, resp.bounded
    ((101,), True)
    """
    cfg = as_config(config)
    check_mode(mode)
    ref = make_reference(reference)
    t = _grid(cfg, duration, dt)
    if cfg.sampled:  # stepped exactly, sample by sample: no solver's setting applies
        for name, value, idle in (("method", method, "auto"), ("rtol", rtol, None),
                                  ("atol", atol, None)):
            if value != idle:
                raise ValueError(f"{name}={value!r} does not apply to a sampled loop "
                                 f"(config.sampling is set: the plant is stepped exactly "
                                 f"between samples, no solver is used); leave {name} out")
    rtol = DEFAULT_RTOL if rtol is None else _v.real("rtol", rtol, positive=True)
    if not _RTOL_MIN <= rtol < 1:  # below it scipy clamps rtol, and the compiled BDF's
        raise ValueError(f"rtol must be in [{_RTOL_MIN:.3g}, 1), got {rtol!r}")  # Newton stalls
    atol = DEFAULT_ATOL if atol is None else _v.real("atol", atol, positive=True)
    max_step = _v.real("max_step", max_step, positive=True)
    check_method(method)
    _v.choice("backend", backend, BACKEND_NAMES)
    if not isinstance(on_unbounded, str) or on_unbounded not in ON_UNBOUNDED:
        raise ValueError(f"on_unbounded must be one of {', '.join(ON_UNBOUNDED)}, "
                         f"got {on_unbounded!r}")
    if max_steps is None:
        max_steps = int(STEPS_PER_SECOND * max(float(t[-1]), 5.0))
    guard = RunGuard(_v.integer("max_steps", max_steps, minimum=1))
    ref_run, dist_run, watched = _guard_inputs(ref, disturbance, mode, t)
    _warn_aliasing(ref, t)
    _warn_cost(cfg, mode, backend, ref_run, t)
    scenario = Scenario(cfg, mode, ref_run, dist_run, noise, actuator_change, inverse_model,
                        t=t, states=states)  # (the Scenario checks it)
    run = BACKENDS["sampled" if scenario.sampled else "continuous", backend]
    solver = Solver(rtol, atol, method, max_step)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            resp = run(scenario, solver, guard)
    except SimulationError as exc:
        t_fail = exc.t
        if math.isnan(t_fail) and watched:  # raised inside a callable: say when
            t_fail = max(w.t_last for w in watched)
        # the solver's own complaints (LSODA warns before it fails) belong to the error
        notes = list(dict.fromkeys(" ".join(str(w.message).split()) for w in caught
                                   if issubclass(w.category, UserWarning)))
        message = _name_suspects(exc.solver_message, cfg, mode)
        message += "".join(f"; solver warning: {n}" for n in notes)
        raise SimulationError(exc.mode, t_fail, message) from exc
    for w in caught:  # a successful run: pass the warnings on, through the usual filters
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if not scenario.states and resp.nstates:  # a runner that made them anyway
        resp.x, resp.nstates, resp.state_labels = np.zeros((0, len(resp.time))), 0, None
    resp.mode = mode
    resp.reference = ref.name
    _record_resolution(resp, scenario, ref_run, dist_run)
    # the loop has no exogenous input (w_d is made inside it): plot the outputs only,
    # as python-control's own step_response does, so that resp.plot() works as is
    resp.plot_inputs = False
    check_bounded(resp, scenario, on_unbounded)
    return resp


#: the solvers' generic guesses at why a run needed too many or too small steps
_GUESSES = ("(an exact sign, delta = 0, or an extreme gain?)", "(an exact sign, delta = 0?)")
#: a time (or velocity) scale below this makes the loop chatter at any step: named
FAST_SCALE = 1e-5


def _name_suspects(message: str, cfg, mode: str) -> str:
    """The solver's generic guess replaced by what in ``cfg`` makes the loop this hard:
    an exact sign, or a time or velocity scale below :data:`FAST_SCALE` (a backlash's
    ``time_constant = 1e-9`` or a friction's ``velocity_scale = 1e-9`` got the guess
    "an exact sign, delta = 0, or an extreme gain?")."""
    guess = next((g for g in _GUESSES if g in message), None)
    if guess is None:
        return message
    found = []
    comp, pi, fr = cfg.compensator, cfg.pi, cfg.plant.friction
    if mode == "nn" and comp.delta == 0 and comp.use_robust:
        found.append("compensator.delta = 0 (an exact sign in v2)")
    if pi.robust_gain > 0 and pi.delta == 0:
        found.append("pi.delta = 0 (an exact sign in v1)")
    tau = getattr(cfg.actuator, "time_constant", None)
    if cfg.actuator.nstates and tau is not None and tau < FAST_SCALE:
        found.append(f"actuator.time_constant = {tau:g} s (the play's memory relaxes that "
                     "fast)")
    if fr is not None and fr.coulomb > 0 and fr.velocity_scale < FAST_SCALE:
        found.append(f"plant.friction.velocity_scale = {fr.velocity_scale:g} rad/s (Coulomb "
                     f"friction a near-step tanh(w / {fr.velocity_scale:g}))")
    if not found:
        return message
    return message.replace(guess, "(here: " + "; ".join(found) + ")")


def _record_resolution(resp, scenario, ref, disturbance) -> None:
    """What the grid must resolve, for :func:`pwlcomp.metrics`: the times the reference
    and the disturbance jump (``resp.jumps``) and the loop's fastest time constant
    (``resp.fast_time_constant``; ``None`` for a sampled loop, reported at its own samples)."""
    t_end = float(scenario.t[-1])
    jumps = list(breaks_of(ref, t_end))
    if disturbance is not None:
        jumps += list(disturbance.breaks(t_end))
    resp.jumps = np.unique(np.asarray(jumps, dtype=float))
    resp.fast_time_constant = (None if scenario.sampled
                               else fastest_time_constant(scenario.config))


def resolve_backend(backend: str | None = None) -> str:
    """The simulation backend to use: ``"fused"`` unless ``"blocks"`` is asked for.

    Parameters
    ----------
    backend : {None, 'auto', 'blocks', 'fused'}
        ``None``/``'auto'`` is ``'fused'`` (numba is a dependency); a name is
        checked and returned.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For an unknown name.

    Examples
    --------
    >>> resolve_backend("blocks"), resolve_backend("auto")
    ('blocks', 'fused')
    """
    if backend in (None, "auto"):
        return "fused"
    return _v.choice("backend", backend, ("auto", *BACKEND_NAMES))
