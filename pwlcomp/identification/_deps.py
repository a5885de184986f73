"""The parts of pwlcomp that :mod:`pwlcomp.identification` uses, imported in one place.

Everything the identification package takes from the rest of pwlcomp comes through
here, so that a move of those modules is one edit in this file. Importing it imports
the actuator models (and numba behind them): the package's modules import it inside
their functions, never at their own import, so that ``pwlcomp --help`` stays cheap.
"""

from __future__ import annotations

from .. import _io, _validate
from ..nonlinearity import DeadZone, Nonlinearity, PiecewiseLinear, Saturation
from ..params import ConfigError, PaperConfig, PlantParams, load_config

__all__ = ["DeadZone", "Nonlinearity", "PiecewiseLinear", "Saturation", "PlantParams",
           "PaperConfig", "ConfigError", "load_config", "_io", "_validate"]
