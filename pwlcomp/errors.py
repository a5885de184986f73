"""What a failed or doubtful run raises or warns: pwlcomp's exception and warnings.

* :class:`SimulationError` — the one exception a failed run raises.
* :class:`PwlcompWarning` and its subclasses — a run that finished but whose
  grid, cost or bound deserves a word.
"""

from __future__ import annotations

__all__ = [
    "SimulationError",
    "PwlcompWarning",
    "OutputGridWarning",
    "SlowRunWarning",
    "UnboundedRunWarning",
    "UncheckedRunWarning",
    "UnstableSettingsWarning",
]


class SimulationError(RuntimeError):
    """The solver failed or the state left the finite numbers.

    The one exception a failed run raises (see :func:`pwlcomp.simulate`). The
    attributes ``mode``, ``t`` and ``solver_message`` hold the parameters; the
    message reads ``simulation of mode 'nn' failed at t = 3.2 s: ...``. It
    pickles with them (a process pool hands it back whole).

    Parameters
    ----------
    mode : str
        The loop that failed.
    t : float
        The simulated time reached (s; NaN if unknown).
    solver_message : str
        What went wrong.

    Examples
    --------
    >>> str(SimulationError("nn", 3.2, "diverged"))
    "simulation of mode 'nn' failed at t = 3.2 s: diverged"
    """

    def __init__(self, mode, t, solver_message):
        self.mode, self.t, self.solver_message = mode, t, solver_message
        super().__init__(
            f"simulation of mode {mode!r} failed at t = {t:.6g} s: {solver_message}"
        )

    def __reduce__(self):  # pickles across process pools with its attributes
        return (type(self), (self.mode, self.t, self.solver_message))


class PwlcompWarning(UserWarning):
    """Base class of pwlcomp's warnings."""


class OutputGridWarning(PwlcompWarning):
    """The output grid does not show the run as asked.

    Either the reference is faster than the grid can represent (a sine above
    the grid's Nyquist frequency ``π/dt``, a square wave whose half-period is
    shorter than ``dt``: the reported signals are aliased), or ``dt`` does not
    divide the duration and the grid's spacing was rounded (the message says
    the spacing used). See :func:`pwlcomp.time_grid` and :func:`pwlcomp.simulate`.
    """


class SlowRunWarning(PwlcompWarning):
    """A run about to start will take minutes; the message says why and about how long.

    See :func:`pwlcomp.simulate` (a slow Python reference, a large network on the
    blocks backend).
    """


class UnboundedRunWarning(PwlcompWarning):
    """A run finished, but its velocity went far beyond what the loop can produce.

    See :func:`pwlcomp.simulate` (``on_unbounded``) and :func:`pwlcomp.linear_bound`.
    """


class UncheckedRunWarning(PwlcompWarning):
    """A run finished, but its bound could not be computed, so it was not checked.

    :func:`pwlcomp.linear_bound` is unknown (``nan``) for a sampled loop whose
    impulse response decays over more samples than are computed (a sample time
    far shorter than the loop's slowest time constant). The run then records
    ``bounded = None``; it is never judged against a bound of 0. See
    :func:`pwlcomp.simulate`.
    """


class UnstableSettingsWarning(PwlcompWarning):
    """Settings the package itself knows to be unstable (an export, a sampled loop).

    The inner torque loop's gain per sample above its critical value, e.g. the
    paper's ``δ`` at 1 ms: :func:`pwlcomp.design_for_sampling` gives stable
    ones. See :func:`pwlcomp.export_c`.
    """
