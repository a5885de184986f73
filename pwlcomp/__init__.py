"""pwlcomp: neural-network compensation of multi-segment piecewise-linear actuators.

An implementation of Jun Oh Jang, "Neural Networks Compensation of Systems
with Multi-segment Piecewise Linear Nonlinearities", on python-control.

The package is lazy (PEP 562): ``import pwlcomp`` imports none of its
submodules, and ``pwlcomp.X`` (or ``from pwlcomp import X``) imports the one
submodule that defines ``X`` on first use. So ``import pwlcomp`` and
``pwlcomp --help`` do not pay for python-control, which imports
``matplotlib.pyplot`` and scipy.signal (about 1 s); ``pwlcomp.PaperConfig()``
does not import them either. ``__all__`` and ``dir(pwlcomp)`` list the public
API as before; a submodule (``pwlcomp.fused``) is imported on attribute access
too.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING

from . import _mpl

__version__ = "0.1.0"

#: public name -> the submodule that defines it (imported on first access)
_EXPORTS = {
    "PiecewiseLinear": "nonlinearity",
    "DeadZone": "nonlinearity",
    "Saturation": "nonlinearity",
    "Backlash": "nonlinearity",
    "Nonlinearity": "nonlinearity",
    "Friction": "params",
    "PlantParams": "params",
    "PIParams": "params",
    "FilterParams": "params",
    "CompensatorParams": "params",
    "PaperConfig": "params",
    "SamplingParams": "params",
    "design_for_sampling": "design",
    "plant": "blocks",
    "pi_controller": "blocks",
    "derivative_filter": "blocks",
    "actuator": "blocks",
    "inverse_actuator": "blocks",
    "signal_source": "blocks",
    "nn_compensator": "compensator",
    "nn_initial_state": "compensator",
    "nn_state_names": "compensator",
    "closed_loop": "loop",
    "initial_state": "blocks",
    "MODES": "loop",
    "LOOP_OUTPUTS": "loop",
    "Reference": "references",
    "Sine": "references",
    "Square": "references",
    "FunctionReference": "references",
    "simulate": "simulation",
    "metrics": "measure",
    "time_grid": "simulation",
    "SimulationError": "solver",
    "PwlcompWarning": "solver",
    "UnboundedRunWarning": "solver",
    "OutputGridWarning": "solver",
    "SlowRunWarning": "solver",
    "linear_bound": "bounds",
    "StepDisturbance": "faults",
    "MeasurementNoise": "faults",
    "ActuatorChange": "faults",
    "sweep": "sweeps",
    "monte_carlo": "sweeps",
    "draw_configs": "sweeps",
    "analyze": "analysis",
    "theorem2": "analysis",
    "absolute_stability": "stability",
    "predict_limit_cycles": "stability",
    "biased_describing_function": "descfcn",
    "ConfigError": "config",
    "load_config": "config",
    "loads_config": "config",
    "dumps_config": "config",
    "identify_actuator": "identification",
    "ActuatorFit": "identification",
}

#: the public API (the keys of _EXPORTS; tests/test_import.py checks they agree)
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
    "SlowRunWarning",
    "linear_bound",
    "StepDisturbance",
    "MeasurementNoise",
    "ActuatorChange",
    "sweep",
    "monte_carlo",
    "draw_configs",
    "analyze",
    "theorem2",
    "absolute_stability",
    "predict_limit_cycles",
    "biased_describing_function",
    "ConfigError",
    "load_config",
    "loads_config",
    "dumps_config",
    "identify_actuator",
    "ActuatorFit",
]

if TYPE_CHECKING:  # what type checkers and IDEs see: the eager imports of old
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
    from .descfcn import biased_describing_function
    from .design import design_for_sampling
    from .faults import ActuatorChange, MeasurementNoise, StepDisturbance
    from .identification import ActuatorFit, identify_actuator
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
    from .solver import (
        OutputGridWarning,
        PwlcompWarning,
        SimulationError,
        SlowRunWarning,
        UnboundedRunWarning,
    )
    from .stability import absolute_stability, predict_limit_cycles
    from .sweeps import draw_configs, monte_carlo, sweep

# matplotlib refuses to import under an invalid MPLBACKEND, and python-control
# imports it: import it now without the variable if it is invalid (cheap
# otherwise; pwlcomp draws on the Agg canvas whatever the backend)
_mpl.tolerate_bad_backend()


def __getattr__(name: str):
    """Import the submodule behind a public name (or a submodule) on first access."""
    module = _EXPORTS.get(name)
    if module is None:
        if name.startswith("_") or importlib.util.find_spec(f"{__name__}.{name}") is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        return importlib.import_module(f".{name}", __name__)  # a submodule: pwlcomp.fused
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    _mpl.warn_if_ignored(stacklevel=2)  # at the caller's line
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
