"""The one seam between :func:`pwlcomp.simulate` and the code that runs a loop.

:data:`BACKENDS` maps ``(domain, name)`` -- ``domain`` is ``"continuous"`` or
``"sampled"`` (``config.sampling`` set), ``name`` the ``backend`` argument --
to a *runner*, ``run(scenario, solver, guard) -> control.TimeResponseData``.
A runner honours these rules (scipy's ``OdeSolver`` states its contract the
same way), so that :func:`~pwlcomp.simulation.driver.simulate` can treat every
runner alike:

1. It takes the :class:`~pwlcomp.loops.scenario.Scenario` as it is: the
   configuration, the mode, the signals and the grid ``scenario.t`` were
   checked when it was made, and are not checked again.
2. It starts from the loop's initial state at ``t[0]`` and returns the
   outputs :data:`~pwlcomp.loops.modes.LOOP_OUTPUTS` and every state at each
   time of ``t``, the states named and ordered as
   :func:`pwlcomp.loops.layout.state_layout` gives them (the block diagram's), the
   system named as there. With ``scenario.states`` False it may leave the states
   out (``simulate`` drops any it returns then).
3. It computes every equation with the blocks' and the compensators' own
   kernels (:mod:`pwlcomp.blocks`, :mod:`pwlcomp.compensators`,
   :mod:`pwlcomp.nonlinearity.kernels`): no runner has an equation of its own.
4. A continuous runner honours ``solver`` (its tolerances, method and largest
   step) and hands ``guard`` to every integration as its terminal event (or
   counts its own accepted steps against ``guard.max_steps`` and sets
   ``guard.t_stop``, as ``solve_ivp`` would); a sampled runner ignores both and
   checks every sample's state against
   :data:`~pwlcomp.simulation.guard.DIVERGENCE_LIMIT`.
5. It ends with :func:`~pwlcomp.simulation.guard.check_response` (continuous)
   or :func:`~pwlcomp.simulation.guard.check_sampled_response` (sampled): a
   failed run raises :class:`~pwlcomp.errors.SimulationError` with the time
   reached, and never returns. An exception that a Python reference or
   disturbance raises becomes a ``SimulationError`` whose time may be NaN
   (:func:`~pwlcomp.simulation.driver.simulate` then fills in the time).
6. It warns through ``warnings`` only: ``simulate`` collects the warnings of
   the run and passes them on (a success) or folds them into the error.
7. The fused and the blocks runner of a domain agree: bit for bit in the
   sampled domain, to the solvers' tolerances in the continuous one (tested
   for every mode).
"""

from __future__ import annotations

from .blocks import simulate_blocks, simulate_sampled_blocks
from .fused import simulate_fused, simulate_sampled_fused
from .guard import BACKEND_NAMES

__all__ = ["BACKENDS", "DOMAINS", "BACKEND_NAMES"]

#: the domains of a loop: continuous, or sampled (``config.sampling`` set)
DOMAINS = ("continuous", "sampled")

#: ``(domain, backend name) -> runner``, each honouring the rules of the module docstring
BACKENDS = {
    ("continuous", "fused"): simulate_fused,
    ("continuous", "blocks"): simulate_blocks,
    ("sampled", "fused"): simulate_sampled_fused,
    ("sampled", "blocks"): simulate_sampled_blocks,
}
