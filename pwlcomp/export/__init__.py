"""The digital controller taken out of pwlcomp: C99 source, and what is built from it.

A sampled configuration's controller (:func:`pwlcomp.loops.discrete.controller_step`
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

from typing import TYPE_CHECKING

from .._lazy import lazy_names

#: name -> the module of this package that defines it (imported on first access)
_EXPORTS = {
    "export_c": "c",
    "c_source": "c",
    "check_export": "c",
    "inner_loop_report": "c",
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

#: the public names of this layer (part of ``pwlcomp.__all__``); the others of
#: :data:`_EXPORTS` are reachable here too (``pwlcomp.export.compile_c``)
__all__ = ["export_c", "export_fmu"]

if TYPE_CHECKING:  # what type checkers see: the names, re-exported
    from .c import EXPORTED_MODES as EXPORTED_MODES
    from .c import HEADER as HEADER
    from .c import PRECISIONS as PRECISIONS
    from .c import SOURCE as SOURCE
    from .c import c_source as c_source
    from .c import check_export as check_export
    from .c import export_c
    from .c import inner_loop_report as inner_loop_report
    from .fmu import FMI_VERSIONS as FMI_VERSIONS
    from .fmu import export_fmu
    from .fmu import fmu_files as fmu_files
    from .host import CFLAGS as CFLAGS
    from .host import STRICT_FLAGS as STRICT_FLAGS
    from .host import CController as CController
    from .host import compile_c as compile_c
    from .host import drive as drive


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
