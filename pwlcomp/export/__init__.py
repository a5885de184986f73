"""The digital controller taken out of pwlcomp: C99 source, and what is built from it.

A sampled configuration's controller (:func:`pwlcomp.discrete.controller_step`
for one compensator mode, with its parameters and initial state baked in)
leaves the package as C source: :func:`export_c` writes
``pwlcomp_controller.h`` and ``pwlcomp_controller.c``, which the test suite
compiles and compares bit for bit with the Python step, in double or in
float32 for a single-precision FPU. :func:`compile_c`, :class:`CController`
and :func:`drive` compile such a file, load it and run the simulated plant
under it. :func:`export_fmu` wraps the controller in an FMI 2.0 or 3.0
Co-Simulation FMU for Simulink, OpenModelica, Dymola, Silver or FMPy.

Like :mod:`pwlcomp` itself, this package is lazy: ``import pwlcomp.export``
imports none of its modules, and a name below imports the one module that
defines it on first use (so that the command line can describe its export
subcommands without importing the loops).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: public name -> the module of this package that defines it
_EXPORTS = {
    "export_c": "c",
    "c_source": "c",
    "check_export": "c",
    "inner_loop_report": "c",
    "UnstableSettingsWarning": "c",
    "EXPORTED_MODES": "c",
    "PRECISIONS": "c",
    "HEADER": "c",
    "SOURCE": "c",
    "compile_c": "host",
    "CController": "host",
    "drive": "host",
    "CFLAGS": "host",
    "STRICT_FLAGS": "host",
    "export_fmu": "fmu",
    "fmu_files": "fmu",
    "FMI_VERSIONS": "fmu",
}

__all__ = [
    "export_c",
    "c_source",
    "check_export",
    "inner_loop_report",
    "UnstableSettingsWarning",
    "EXPORTED_MODES",
    "PRECISIONS",
    "HEADER",
    "SOURCE",
    "compile_c",
    "CController",
    "drive",
    "CFLAGS",
    "STRICT_FLAGS",
    "export_fmu",
    "fmu_files",
    "FMI_VERSIONS",
]

if TYPE_CHECKING:
    from .c import (
        EXPORTED_MODES,
        HEADER,
        PRECISIONS,
        SOURCE,
        UnstableSettingsWarning,
        c_source,
        check_export,
        export_c,
        inner_loop_report,
    )
    from .fmu import FMI_VERSIONS, export_fmu, fmu_files
    from .host import CFLAGS, STRICT_FLAGS, CController, compile_c, drive


def __getattr__(name: str):
    """Import the module behind a public name on first access."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
