"""Analysis of the PI-only loop, without simulating the compensated one.

``pwlcomp analyze`` linearises the uncompensated loop ``T = P(T_des)`` on each
actuator segment and checks Theorem 2's gain conditions
(:mod:`~pwlcomp.analysis.linear`); that every segment's linearisation is
stable proves nothing about the nonlinear loop (Aizerman's conjecture is
false), so the other modules answer the two further questions:

=====================================  =========================================
:mod:`~pwlcomp.analysis.linear`        linearisation segment by segment,
                                       Theorem 2 and the bounds (49)-(50)
:mod:`~pwlcomp.analysis.lure`          the loop as a Lur'e system ``σ = -G(s)
                                       φ(σ)``: ``G`` (:func:`loop_transfer_function`),
                                       the loop from pwlcomp's blocks
                                       (:func:`lure_loop`) and its simulation
                                       (:func:`simulate_lure`), with optional
                                       lags between actuator and plant
:mod:`~pwlcomp.analysis.absolute`      is the loop stable for *every* static map
                                       in the actuator's sector?
                                       (:func:`absolute_stability`,
                                       :func:`circle_criterion`,
                                       :func:`popov_criterion`)
:mod:`~pwlcomp.analysis.limit_cycles`  where does it oscillate?
                                       (:func:`predict_limit_cycles` by
                                       describing functions, :func:`oscillation`
                                       to measure a simulated cycle)
:mod:`~pwlcomp.analysis.bounds`        L1 norms and the most ``|w|`` the linear
                                       loop can produce (:func:`linear_bound`):
                                       every run's bounded-ness check
=====================================  =========================================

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

from ..nonlinearity.sectors import map_sector
from ._freqpoly import popov_polynomials
from .absolute import absolute_stability, actuator_sector, circle_criterion, popov_criterion
from .bounds import linear_bound
from .limit_cycles import limit_cycles, oscillation, phase_crossovers, predict_limit_cycles
from .linear import analyze, analyze_segment, limit_cycle_report, segment_loops, theorem2
from .lure import loop_transfer_function, lure_loop, simulate_lure

__all__ = [
    "analyze",
    "analyze_segment",
    "segment_loops",
    "theorem2",
    "limit_cycle_report",
    "linear_bound",
    "loop_transfer_function",
    "map_sector",
    "actuator_sector",
    "popov_polynomials",
    "circle_criterion",
    "popov_criterion",
    "absolute_stability",
    "phase_crossovers",
    "limit_cycles",
    "predict_limit_cycles",
    "lure_loop",
    "simulate_lure",
    "oscillation",
]
