"""The compensators between the PI law and the actuator: one module each.

Each module holds one compensator whole: its kernels (``@jitable``: the
continuous rate, the sampled step), its blocks, and the object of
:class:`~pwlcomp.compensators.base.Compensator` through which the loops and
the backends ask for what they need (:data:`COMPENSATORS`, by mode). Its
parameters are a dataclass of :mod:`pwlcomp.params.compensators`.

* :mod:`~pwlcomp.compensators.base`: the interface;
* :mod:`~pwlcomp.compensators.inverse`: the fixed inverse of an assumed model
  (mode ``"inverse"``);
* :mod:`~pwlcomp.compensators.nn`: the paper's NN compensator (Eqs. 24, 27, 32,
  33; mode ``"nn"``);
* :mod:`~pwlcomp.compensators.torque_loop`: the rival, integral action on the
  measured torque;
* :mod:`~pwlcomp.compensators.adaptive_inverse`: the rival, an inverse whose
  slopes are learnt online;
* :mod:`~pwlcomp.compensators.common`: what they read of the actuator model;
* :mod:`~pwlcomp.compensators.inner_loop`: the delayed inner torque loop, its
  critical gain, its margins (with a torque observer's low-pass too) and the
  gain budget;
* :mod:`~pwlcomp.compensators.design`: the sample-time rule
  (:func:`design_for_sampling`).
"""

from .adaptive_inverse import ADAPTIVE_INVERSE
from .base import Compensator as Compensator
from .design import design_for_sampling
from .inner_loop import inner_loop_margins
from .inverse import INVERSE, inverse_actuator
from .nn import NN, nn_compensator, nn_initial_state, nn_state_names
from .torque_loop import TORQUE_LOOP

#: every compensator, by its mode (in the order of :data:`pwlcomp.MODES`)
COMPENSATORS: dict[str, Compensator] = {
    c.mode: c for c in (INVERSE, NN, TORQUE_LOOP, ADAPTIVE_INVERSE)}

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["nn_compensator", "nn_initial_state", "nn_state_names", "inverse_actuator",
           "design_for_sampling", "inner_loop_margins"]
