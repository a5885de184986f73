"""The loop's blocks: plant, PI law, derivative filter, actuator, signal sources.

Each module holds one block: its pure kernels (``@jitable``: called from
Python by the block, compiled into the fused backends), its step in a sampled
loop, and its factory, which returns a named ``control.NonlinearIOSystem``
whose initial state is the attribute ``x0``. The compensators that sit
between the PI law and the actuator are in :mod:`pwlcomp.compensators`.

==================  ==========================================================
:mod:`~.plant`      ``M ẇ + B w + T_f(w) + T_d = T`` (Eq. 7); its exact
                    zero-order-hold step
:mod:`~.pi`         the PI law (Eq. 10) with ``v1`` (Eq. 11) and ``f̂`` (Eq. 9)
:mod:`~.filter`     the derivative filter ``gain·s/(s + pole)``
:mod:`~.observer`   the torque observer from the measured speed (a drive
                    without a torque sensor)
:mod:`~.actuator`   ``T = P(u)`` from its kernel (:mod:`pwlcomp.nonlinearity`)
:mod:`~.sources`    references and disturbances as blocks; the initial state
                    of any diagram of these blocks
==================  ==========================================================
"""

from .actuation import actuator
from .filter import derivative_filter
from .pi import pi_controller
from .servo import plant
from .sources import initial_state, signal_source

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["plant", "pi_controller", "derivative_filter", "actuator", "signal_source",
           "initial_state"]
