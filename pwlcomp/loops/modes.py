"""The loops there are: the modes, their codes in the compiled loops, the loops' outputs.

======================  ===================================================
``"linear"``            PI with an ideal actuator ``T = T_des`` (the paper's
                        "without nonlinearity")
``"pwl"``               PI with the uncompensated actuator ``T = P(T_des)``
``"inverse"``           PI plus a fixed inverse ``u = P̂⁻¹(T_des)`` of an
                        assumed model
``"nn"``                PI plus the NN compensator (Fig. 5)
``"torque_loop"``       PI plus the rival torque loop
``"adaptive_inverse"``  PI plus the rival adaptive inverse
======================  ===================================================

Every mode but the first two is a compensator of
:data:`pwlcomp.compensators.COMPENSATORS`, in its order.
"""

from __future__ import annotations

from .. import _validate as _v
from ..compensators import COMPENSATORS

__all__ = ["MODES", "PAPER_MODES", "MEASURES_T", "LOOP_OUTPUTS", "MODE_CODE", "check_mode",
           "LINEAR", "PWL", "INVERSE", "NN", "TORQUE_LOOP", "ADAPTIVE"]

#: the loops :func:`pwlcomp.closed_loop` builds (see the module docstring)
MODES = ("linear", "pwl", *COMPENSATORS)
#: the modes of the paper (its figures and the reproduction)
PAPER_MODES = ("linear", "pwl", "inverse", "nn")
#: the compensators that measure the actuator output T (sensor noise reaches them)
MEASURES_T = tuple(m for m, c in COMPENSATORS.items() if c.measures_T)
#: outputs of every closed loop, in this order
LOOP_OUTPUTS = ("w", "w_d", "e", "T_des", "u", "T")
#: each mode's integer code in the compiled loops (their only branches on the mode)
MODE_CODE = {m: i for i, m in enumerate(MODES)}
LINEAR, PWL, INVERSE, NN, TORQUE_LOOP, ADAPTIVE = (
    MODE_CODE[m] for m in ("linear", "pwl", "inverse", "nn", "torque_loop", "adaptive_inverse"))


def check_mode(mode) -> str:
    """Return ``mode`` if it is one of :data:`MODES`, else raise ``ValueError``.

    Parameters
    ----------
    mode : str
        The candidate mode.

    Returns
    -------
    str
        ``mode``.

    Raises
    ------
    ValueError
        For anything not in :data:`MODES` (the message lists them).

    Examples
    --------
    >>> check_mode("nn")
    'nn'
    """
    return _v.choice("mode", mode, MODES)
