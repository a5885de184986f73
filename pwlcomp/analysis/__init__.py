"""Analysis of the PI-only loop, without simulating the compensated one.

``pwlcomp analyze`` linearises the uncompensated loop ``T = P(T_des)`` on each
actuator segment and checks Theorem 2's gain conditions
(:mod:`~pwlcomp.analysis.linear`); that every segment's linearisation is
stable proves nothing about the nonlinear loop (Aizerman's conjecture is
false), so the other modules answer the two further questions:

* :mod:`~pwlcomp.analysis.linear`: linearisation segment by segment, and the
  report of ``pwlcomp analyze``;
* :mod:`~pwlcomp.analysis.theorem`: Theorem 2's gain conditions and the bounds
  (49)-(50);
* :mod:`~pwlcomp.analysis.lure`: the loop as a Lur'e system ``σ = -G(s) φ(σ)``:
  ``G`` (:func:`loop_transfer_function`), the loop from pwlcomp's blocks
  (:func:`lure_loop`) and its simulation (:func:`simulate_lure`), with
  optional lags between actuator and plant;
* :mod:`~pwlcomp.analysis.absolute`: is the loop stable for *every* static map
  in the actuator's sector? (:func:`absolute_stability`,
  :func:`circle_criterion`, :func:`popov_criterion`);
* :mod:`~pwlcomp.analysis.cycles`: where does it oscillate?
  (:func:`predict_limit_cycles` by describing functions, :func:`oscillation`
  to measure a simulated cycle);
* :mod:`~pwlcomp.analysis.bounds`: L1 norms and the most ``|w|`` the linear
  loop can produce (:func:`linear_bound`): every run's bounded-ness check.

The sector of a static map (:func:`~pwlcomp.nonlinearity.sectors.map_sector`)
and the closed-form describing functions
(:mod:`pwlcomp.nonlinearity.descfcn`) belong to the actuator models.

Examples
--------
The paper's loop: guaranteed stable for every map in ``[0.5, ∞)``, and no
limit cycle (its phase stays in (-90°, 0°)).

>>> r = absolute_stability()
>>> r["popov"]["holds"], r["guaranteed_sector"]["upper"], predict_limit_cycles()
(True, None, [])
"""

from __future__ import annotations

from ..nonlinearity.sectors import map_sector as map_sector
from ._freqpoly import popov_polynomials as popov_polynomials
from .absolute import absolute_stability
from .absolute import actuator_sector as actuator_sector
from .absolute import circle_criterion as circle_criterion
from .absolute import popov_criterion as popov_criterion
from .bounds import linear_bound
from .cycles import limit_cycles as limit_cycles
from .cycles import oscillation as oscillation
from .cycles import phase_crossovers as phase_crossovers
from .cycles import predict_limit_cycles
from .linear import analyze
from .linear import analyze_segment as analyze_segment
from .linear import limit_cycle_report as limit_cycle_report
from .linear import segment_loops as segment_loops
from .lure import loop_transfer_function as loop_transfer_function
from .lure import lure_loop as lure_loop
from .lure import simulate_lure as simulate_lure
from .theorem import theorem2

#: the public names of this layer (part of ``pwlcomp.__all__``); the tools of its
#: modules above are reachable here too (``pwlcomp.analysis.simulate_lure``)
__all__ = ["analyze", "theorem2", "linear_bound", "absolute_stability",
           "predict_limit_cycles"]
