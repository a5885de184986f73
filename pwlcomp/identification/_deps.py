"""The parts of pwlcomp that :mod:`pwlcomp.identification` uses, imported in one place.

Everything the identification package takes from the rest of pwlcomp comes through
here, so that a move of those modules is one edit in this file. Importing it imports
the actuator models (and numba behind them): the package's modules import it inside
their functions, never at their own import, so that ``pwlcomp --help`` stays cheap.
"""

from __future__ import annotations

from pwlcomp import _io, _validate
from pwlcomp.config import ConfigError, load_config
from pwlcomp.nonlinearity import DeadZone, Nonlinearity, PiecewiseLinear, Saturation
from pwlcomp.params import PaperConfig, PlantParams

__all__ = ["DeadZone", "Nonlinearity", "PiecewiseLinear", "Saturation", "PlantParams",
           "PaperConfig", "ConfigError", "load_config", "_io", "_validate"]
