"""What every backend shares about a run: its errors, its guard, its final checks.

This module sits below both simulation backends (:mod:`pwlcomp.simulation`'s
block diagram and :mod:`pwlcomp.simulation.fused.continuous`), so neither imports the other's
internals and no state is passed behind their backs: a run's
:class:`RunGuard` is created by :func:`pwlcomp.simulate` and handed to the
backend, which passes it to ``solve_ivp`` as its terminal event and to
:func:`check_response` at the end.

* :class:`SimulationError` — the one exception a failed run raises.
* :class:`RunGuard` — the divergence stop (a state reaching
  :data:`DIVERGENCE_LIMIT`) and the step budget (``max_steps``) as one
  ``solve_ivp`` event.
* :func:`check_response` — a finished response that is stopped, diverged,
  short or non-finite raises.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import SimulationError

__all__ = [
    "RunGuard",
    "check_response",
    "check_method",
    "BACKEND_NAMES",
    "Solver",
    "SOLVE_IVP_METHODS",
    "IMPLICIT_METHODS",
    "METHODS",
    "DIVERGENCE_LIMIT",
    "STEPS_PER_SECOND",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_DT",
    "DEFAULT_MAX_STEP",
    "check_sampled_response",
    "DIVERGED",
]

#: the simulation backends of :func:`pwlcomp.simulate`, by name
BACKEND_NAMES = ("blocks", "fused")
#: the methods of scipy.integrate.solve_ivp
SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: solve_ivp methods that use a Jacobian (the fused backend passes its compiled one)
IMPLICIT_METHODS = ("LSODA", "BDF", "Radau")
#: every ``method`` of :func:`pwlcomp.simulate`: a solve_ivp method, or "auto" (each
#: backend's own solver: the fused backend's compiled BDF, LSODA for the blocks)
METHODS = (*SOLVE_IVP_METHODS, "auto")
#: a run whose state leaves [-DIVERGENCE_LIMIT, DIVERGENCE_LIMIT] is stopped as diverged
DIVERGENCE_LIMIT = 1e6
#: step budget per simulated second (and at least 5x this in all): healthy runs
#: take ~70 steps/s (4 300/s under sensor noise); a chattering loop (exact sign,
#: delta = 0) or an absurd gain takes millions and would otherwise run for hours
STEPS_PER_SECOND = 20_000
#: default relative tolerance: tight enough that the integration error in w
#: (about 1e-5 here) is far below the 1e-3 at which results are compared
DEFAULT_RTOL = 1e-6
#: default absolute tolerance (the smallest states, filter_z and W, are ~1e-3)
DEFAULT_ATOL = 1e-8
#: spacing of the output time grid (s)
DEFAULT_DT = 0.01
#: largest solver step (s): no reference feature can be stepped over
DEFAULT_MAX_STEP = 0.05


@dataclass(frozen=True)
class Solver:
    """The continuous solver's settings of one run (a sampled loop needs none).

    :func:`pwlcomp.simulate` checks them and hands them to the backend.

    Parameters
    ----------
    rtol, atol : float
        The tolerances (:data:`DEFAULT_RTOL`, :data:`DEFAULT_ATOL`).
    method : str
        ``"auto"`` (the backend's own) or a ``solve_ivp`` method
        (:data:`METHODS`).
    max_step : float
        The largest step (s), :data:`DEFAULT_MAX_STEP`.
    """

    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    method: str = "auto"
    max_step: float = DEFAULT_MAX_STEP


def check_method(method) -> str:
    """Return ``method`` if it is ``"auto"`` or a ``solve_ivp`` method name, else raise.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.

    Returns
    -------
    str
        ``method``.

    Raises
    ------
    TypeError, ValueError
        For a non-string or an unknown name.
    """
    if not isinstance(method, str):
        raise TypeError(f"method must be a solve_ivp method name or 'auto', got {method!r}")
    return _v.choice("method", method, METHODS)


class RunGuard:
    """The terminal ``solve_ivp`` event of one run: divergence stop and step budget.

    ``solve_ivp`` calls an event once per accepted step, so the guard counts
    steps; once ``max_steps`` is exceeded it stops the run at a time between
    the last two steps, so that the event's root finding sees a clean sign
    change. Its value also crosses zero when ``max |x|`` reaches
    :data:`DIVERGENCE_LIMIT`. One guard serves one run (both backends pass
    the same object to every ``solve_ivp`` call of that run).

    Parameters
    ----------
    max_steps : int
        The step budget, ``>= 1``.

    Examples
    --------
    >>> g = RunGuard(max_steps=2)
    >>> [bool(g(t, np.zeros(1)) > 0) for t in (0.0, 1.0)]
    [True, True]
    >>> bool(g(2.0, np.zeros(1)) < 0), g.t_stop      # the third step is over budget
    (True, 1.5)
    """

    terminal = True  # solve_ivp reads event.terminal

    def __init__(self, max_steps: int):
        self.max_steps = _v.integer("max_steps", max_steps, minimum=1)
        self.steps = 0
        self.t_prev, self.t_stop = 0.0, None
        #: whether a state reached DIVERGENCE_LIMIT (or stopped being a number): a run
        #: that blows up between two output samples stops there, short of the grid
        self.diverged = False

    def __call__(self, t, x):
        """The event's value at ``(t, x)``; it crosses zero when the run must stop.

        Parameters
        ----------
        t : float
            Time of the accepted step.
        x : numpy.ndarray
            The state there.

        Returns
        -------
        float
            ``DIVERGENCE_LIMIT - max |x|``, and once the step budget is spent,
            at most ``t_stop - t``.
        """
        margin = DIVERGENCE_LIMIT - float(np.max(np.abs(x)))
        if not margin > 0:
            self.diverged = True
        if self.t_stop is None:
            self.steps += 1
            if self.steps <= self.max_steps:
                self.t_prev = t
                return margin
            self.t_stop = self.t_prev + 0.5 * (t - self.t_prev)
        return min(margin, self.t_stop - t)


def check_response(resp, mode: str, t, guard: RunGuard | None = None) -> None:
    """Raise :class:`SimulationError` for a failed, diverged, stopped or non-finite run.

    Parameters
    ----------
    resp : control.TimeResponseData
        The finished run.
    mode : str
        Its loop (for the message).
    t : array_like
        The time grid it was asked for.
    guard : RunGuard, optional
        The run's guard: a spent step budget is an error too.

    Raises
    ------
    SimulationError
        If a state ends at or beyond half of :data:`DIVERGENCE_LIMIT`, or the
        guard saw one reach it (between two samples), the step budget was
        spent, the solver failed or stopped short of ``t[-1]``, or a state or
        output is not finite.
    """
    reached = float(resp.time[-1]) if len(resp.time) else 0.0
    states = np.asarray(resp.states)
    last_big = (len(resp.time) and states.size
                and np.max(np.abs(states[..., -1])) >= 0.5 * DIVERGENCE_LIMIT)
    if last_big or (guard is not None and guard.diverged):
        raise SimulationError(mode, reached, f"diverged: a state reached ±{DIVERGENCE_LIMIT:g}")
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


#: the message of a sampled run that left the numbers
DIVERGED = f"diverged: a state reached ±{DIVERGENCE_LIMIT:g} (or became non-finite)"


def check_sampled_response(resp, mode: str) -> None:
    """Raise :class:`SimulationError` for a sampled run that diverged or went non-finite.

    Both backends of the sampled loop end with this check, at the first sample
    where a state leaves ``±DIVERGENCE_LIMIT`` or the finite numbers.

    Parameters
    ----------
    resp : control.TimeResponseData
        The run.
    mode : str
        Its loop (for the message).

    Raises
    ------
    SimulationError
        At the time of the first sample where a state is not strictly inside
        ``±DIVERGENCE_LIMIT`` (NaN included) or an output is not finite; its
        message is :data:`DIVERGED`.
    """
    X = np.asarray(resp.states, dtype=float)
    Y = np.asarray(resp.outputs, dtype=float)
    bad = ~(np.abs(X) < DIVERGENCE_LIMIT).all(axis=0)
    if Y.size:
        bad |= ~np.isfinite(Y).all(axis=0)
    if bad.any():
        k = int(np.argmax(bad))
        raise SimulationError(mode, float(resp.time[k]), DIVERGED)
