"""From a measured log to an actuator model: the piecewise-linear map ``T = P(u)`` fitted.

Every tool in pwlcomp needs the actuator's breakpoints and slopes; a drive engineer
has a log of the command ``u`` and the measured torque ``T``, or only the speed ``w``.
:func:`identify_actuator` fits the map to such a log and says what the data do and do
not identify (:class:`ActuatorFit`): from ``(u, T)`` pairs directly, or from ``(u, w)``
and the plant ``M w' + B w = T`` (:mod:`~pwlcomp.identification.torque`: the exact
zero-order-hold inverse for a staircase command, a zero-phase smoothing derivative for a
smooth one; only ``P/B`` is identifiable from speed, so ``B`` sets the scale). The
number of segments is chosen by the BIC, and a dead zone or a saturation is its own
kind when it explains the data better (:mod:`~pwlcomp.identification.fit`). The
``pwlcomp identify`` command (:mod:`~pwlcomp.identification.command`) reads a CSV log
(:mod:`~pwlcomp.identification.log`) and writes ``actuator.toml``, ``identify.json``
and ``identify.png`` (:mod:`~pwlcomp.identification.figure`).

The package is lazy like pwlcomp itself: importing it (which ``pwlcomp --help`` does,
for the command's arguments) imports neither numpy nor scipy; a name below imports its
module on first use. Everything it takes from the rest of pwlcomp comes through one
private module, ``_deps``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_names

#: name -> the module of this package that defines it (imported on first access)
_EXPORTS = {
    "identify_actuator": "identify",
    "ActuatorFit": "result",
    "IdentificationError": "identify",
    "torque_from_speed": "torque",
    "read_log": "log",
    "LogError": "log",
    "identify_figure": "figure",
}

#: the public names of this layer (part of ``pwlcomp.__all__``); the others of
#: :data:`_EXPORTS` are reachable here too (``pwlcomp.identification.read_log``)
__all__ = ["identify_actuator", "ActuatorFit"]

if TYPE_CHECKING:  # what type checkers see: the names, re-exported
    from .figure import identify_figure as identify_figure
    from .identify import IdentificationError as IdentificationError
    from .identify import identify_actuator
    from .log import LogError as LogError
    from .log import read_log as read_log
    from .result import ActuatorFit
    from .torque import torque_from_speed as torque_from_speed


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
