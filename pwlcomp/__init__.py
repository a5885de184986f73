"""pwlcomp: neural-network compensation of multi-segment piecewise-linear actuators.

An implementation of Jun Oh Jang, "Neural Networks Compensation of Systems
with Multi-segment Piecewise Linear Nonlinearities", on python-control.
"""

from .blocks import (
    actuator,
    derivative_filter,
    inverse_actuator,
    pi_controller,
    plant,
    signal_source,
)
from .compensator import nn_compensator, nn_initial_state, nn_state_names
from .loop import LOOP_OUTPUTS, MODES, closed_loop
from .nonlinearity import Nonlinearity, PiecewiseLinear
from .params import (
    CompensatorParams,
    FilterParams,
    Friction,
    PaperConfig,
    PIParams,
    PlantParams,
)
from .references import FunctionReference, Reference, Sine, Square
from .simulate import SimulationError, metrics, simulate, time_grid

__version__ = "0.1.0"

__all__ = [
    "PiecewiseLinear",
    "Nonlinearity",
    "Friction",
    "PlantParams",
    "PIParams",
    "FilterParams",
    "CompensatorParams",
    "PaperConfig",
    "plant",
    "pi_controller",
    "derivative_filter",
    "actuator",
    "inverse_actuator",
    "signal_source",
    "nn_compensator",
    "nn_initial_state",
    "nn_state_names",
    "closed_loop",
    "MODES",
    "LOOP_OUTPUTS",
    "Reference",
    "Sine",
    "Square",
    "FunctionReference",
    "simulate",
    "metrics",
    "time_grid",
    "SimulationError",
]
