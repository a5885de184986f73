"""Analysis of the PI-only loop beyond linearisation: one namespace for issue 15's tools.

``pwlcomp analyze`` linearises the uncompensated loop ``T = P(T_des)`` on each
actuator segment (:mod:`pwlcomp.analysis`); that every segment's
linearisation is stable proves nothing about the nonlinear loop (Aizerman's
conjecture is false). The modules re-exported here answer the two further
questions:

=============================  ===============================================
:mod:`pwlcomp.lure`            the loop as a Lur'e system ``σ = -G(s) φ(σ)``:
                               ``G`` (:func:`loop_transfer_function`), the
                               loop from pwlcomp's blocks (:func:`lure_loop`)
                               and its simulation (:func:`simulate_lure`),
                               with optional lags between actuator and plant
:mod:`pwlcomp.circle_popov`    is the loop stable for *every* static map in
                               the actuator's sector? (:func:`absolute_stability`,
                               :func:`circle_criterion`, :func:`popov_criterion`)
:mod:`pwlcomp.limit_cycles`    where does it oscillate? (:func:`predict_limit_cycles`
                               by describing functions, :func:`oscillation`
                               to measure a simulated cycle)
:mod:`pwlcomp.sectors`         the sector of a static map (:func:`map_sector`)
:mod:`pwlcomp.descfcn`         the closed-form describing functions behind
                               ``Nonlinearity.describing_function`` and
                               :func:`~pwlcomp.descfcn.biased_describing_function`
=============================  ===============================================

Examples
--------
The paper's loop: guaranteed stable for every map in ``[0.5, ∞)``, and no
limit cycle (its phase stays in (-90°, 0°)).

>>> r = absolute_stability()
>>> r["popov"]["holds"], r["guaranteed_sector"]["upper"], predict_limit_cycles()
(True, None, [])
"""

from __future__ import annotations

from ._freqpoly import popov_polynomials
from .circle_popov import absolute_stability, actuator_sector, circle_criterion, popov_criterion
from .limit_cycles import limit_cycles, oscillation, phase_crossovers, predict_limit_cycles
from .lure import loop_transfer_function, lure_loop, simulate_lure
from .sectors import map_sector

__all__ = [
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
