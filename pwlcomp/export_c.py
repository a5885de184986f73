"""Former home of the C export; it now lives in :mod:`pwlcomp.export`.

``from pwlcomp.export_c import export_c, compile_c, CController, drive`` keeps
working for now; new code imports from :mod:`pwlcomp.export`. Note that
``pwlcomp.export_c`` (an attribute of the package) is the function
:func:`pwlcomp.export.export_c`, not this module.
"""

from __future__ import annotations

from .export import (
    CFLAGS,
    EXPORTED_MODES,
    HEADER,
    SOURCE,
    CController,
    c_source,
    compile_c,
    drive,
    export_c,
)

__all__ = ["export_c", "c_source", "compile_c", "CController", "drive", "EXPORTED_MODES",
           "HEADER", "SOURCE", "CFLAGS"]
