"""The compensators between the PI law and the actuator, one module each.

==========================  ===================================================
:mod:`~.nn`                 the paper's NN compensator (Eqs. 24, 27, 32, 33)
:mod:`~.torque_loop`        the rival: integral action on the measured torque
:mod:`~.adaptive_inverse`   the rival: an inverse with slopes learnt online
:mod:`~.inverse`            the fixed inverse of an assumed actuator model
:mod:`~.inner_loop`         the delayed inner torque loop's critical gain
:mod:`~.design`             the sample-time rule (:func:`design_for_sampling`)
==========================  ===================================================
"""

from .design import design_for_sampling
from .inverse import inverse_actuator
from .nn import nn_compensator, nn_initial_state, nn_state_names

__all__ = ["nn_compensator", "nn_initial_state", "nn_state_names", "inverse_actuator",
           "design_for_sampling"]
