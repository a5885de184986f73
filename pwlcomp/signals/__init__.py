"""What enters a loop from outside: the reference, and the faults of a real drive.

:mod:`~.references` holds the desired velocity ``w_d(t)`` (:class:`Sine`,
:class:`Square`, any callable) with the compiled kernels of the built-in ones;
:mod:`~.faults` the load disturbance, the sensor noise and the actuator's
change mid-run (wear).
"""

from .faults import ActuatorChange, MeasurementNoise, StepDisturbance
from .references import FunctionReference, Reference, Sine, Square
from .references import make_reference as make_reference

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["Reference", "Sine", "Square", "FunctionReference", "StepDisturbance",
           "MeasurementNoise", "ActuatorChange"]
