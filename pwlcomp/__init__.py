"""pwlcomp: neural-network compensation of multi-segment piecewise-linear actuators.

An implementation of Jun Oh Jang, "Neural Networks Compensation of Systems
with Multi-segment Piecewise Linear Nonlinearities", on python-control.

The package is lazy (PEP 562): ``import pwlcomp`` imports none of its
submodules, and ``pwlcomp.X`` (or ``from pwlcomp import X``) imports the one
submodule that defines ``X`` on first use. So ``import pwlcomp`` and
``pwlcomp --help`` do not pay for python-control, which imports
``matplotlib.pyplot`` and scipy.signal (about 1 s); ``pwlcomp.PaperConfig()``
does not import them either. ``__all__`` and ``dir(pwlcomp)`` list the public
API as before; a submodule (``pwlcomp.simulation.fused.continuous``) is imported on attribute access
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
    "design_for_sampling": "compensators.design",
    "plant": "blocks",
    "pi_controller": "blocks",
    "derivative_filter": "blocks",
    "actuator": "blocks",
    "inverse_actuator": "compensators.inverse",
    "signal_source": "blocks",
    "nn_compensator": "compensators.nn",
    "nn_initial_state": "compensators.nn",
    "nn_state_names": "compensators.nn",
    "closed_loop": "loops.continuous",
    "initial_state": "blocks",
    "MODES": "loops.continuous",
    "LOOP_OUTPUTS": "loops.continuous",
    "Reference": "signals.references",
    "Sine": "signals.references",
    "Square": "signals.references",
    "FunctionReference": "signals.references",
    "simulate": "simulation",
    "metrics": "studies.measure",
    "time_grid": "simulation",
    "SimulationError": "errors",
    "PwlcompWarning": "errors",
    "UnboundedRunWarning": "errors",
    "OutputGridWarning": "errors",
    "SlowRunWarning": "errors",
    "linear_bound": "analysis.bounds",
    "StepDisturbance": "signals.faults",
    "MeasurementNoise": "signals.faults",
    "ActuatorChange": "signals.faults",
    "sweep": "studies.sweeps",
    "monte_carlo": "studies.sweeps",
    "draw_configs": "studies.sweeps",
    "analyze": "analysis.linear",
    "theorem2": "analysis.linear",
    "absolute_stability": "analysis",
    "predict_limit_cycles": "analysis",
    "biased_describing_function": "nonlinearity.descfcn",
    "ConfigError": "params.toml",
    "load_config": "params.toml",
    "loads_config": "params.toml",
    "dumps_config": "params.toml",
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
]

if TYPE_CHECKING:  # what type checkers and IDEs see: the eager imports of old
    from .analysis import absolute_stability, predict_limit_cycles
    from .analysis.bounds import linear_bound
    from .analysis.linear import analyze, theorem2
    from .blocks.actuator import actuator
    from .blocks.filter import derivative_filter
    from .blocks.pi import pi_controller
    from .blocks.plant import plant
    from .blocks.sources import initial_state, signal_source
    from .compensators.design import design_for_sampling
    from .compensators.inverse import inverse_actuator
    from .compensators.nn import nn_compensator, nn_initial_state, nn_state_names
    from .errors import (
        OutputGridWarning,
        PwlcompWarning,
        SimulationError,
        SlowRunWarning,
        UnboundedRunWarning,
    )
    from .loops.continuous import LOOP_OUTPUTS, MODES, closed_loop
    from .nonlinearity import Backlash, DeadZone, Nonlinearity, PiecewiseLinear, Saturation
    from .nonlinearity.descfcn import biased_describing_function
    from .params.compensators import CompensatorParams
    from .params.loop import FilterParams, Friction, PIParams, PlantParams
    from .params.paper import PaperConfig
    from .params.sampling import SamplingParams
    from .params.toml import ConfigError, dumps_config, load_config, loads_config
    from .signals.faults import ActuatorChange, MeasurementNoise, StepDisturbance
    from .signals.references import FunctionReference, Reference, Sine, Square
    from .simulation.driver import simulate
    from .simulation.grid import time_grid
    from .studies.measure import metrics
    from .studies.sweeps import draw_configs, monte_carlo, sweep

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
        return importlib.import_module(f".{name}", __name__)  # a subpackage: pwlcomp.simulation
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    _mpl.warn_if_ignored(stacklevel=2)  # at the caller's line
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
