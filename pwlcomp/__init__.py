"""pwlcomp: neural-network compensation of multi-segment piecewise-linear actuators.

An implementation of Jun Oh Jang, "Neural Networks Compensation of Systems
with Multi-segment Piecewise Linear Nonlinearities", on python-control.
"""

from .analysis import analyze, theorem2
from .blocks import (
    actuator,
    derivative_filter,
    initial_state,
    inverse_actuator,
    pi_controller,
    plant,
    signal_source,
)
from .bounds import linear_bound
from .compensator import nn_compensator, nn_initial_state, nn_state_names
from .config import ConfigError, dumps_config, load_config, loads_config
from .design import design_for_sampling
from .faults import ActuatorChange, MeasurementNoise, StepDisturbance
from .loop import LOOP_OUTPUTS, MODES, closed_loop
from .measure import metrics
from .nonlinearity import Backlash, DeadZone, Nonlinearity, PiecewiseLinear, Saturation
from .params import (
    CompensatorParams,
    FilterParams,
    Friction,
    PaperConfig,
    PIParams,
    PlantParams,
    SamplingParams,
)
from .references import FunctionReference, Reference, Sine, Square
from .simulation import simulate, time_grid
from .solver import OutputGridWarning, PwlcompWarning, SimulationError, UnboundedRunWarning
from .sweeps import draw_configs, monte_carlo, sweep

__version__ = "0.1.0"

__all__ = [
    "PiecewiseLinear",
    "DeadZone",
    "Saturation",
    "Backlash",
    "Nonlinearity",
    "Friction",
    "PlantParams",
    "PIParams",
    "FilterParams",
    "CompensatorParams",
    "PaperConfig",
    "SamplingParams",
    "design_for_sampling",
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
    "initial_state",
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
    "PwlcompWarning",
    "UnboundedRunWarning",
    "OutputGridWarning",
    "linear_bound",
    "StepDisturbance",
    "MeasurementNoise",
    "ActuatorChange",
    "sweep",
    "monte_carlo",
    "draw_configs",
    "analyze",
    "theorem2",
    "ConfigError",
    "load_config",
    "loads_config",
    "dumps_config",
]
