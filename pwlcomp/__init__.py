"""pwlcomp: neural-network compensation of multi-segment piecewise-linear actuators.

An implementation of Jun Oh Jang, "Neural Networks Compensation of Systems
with Multi-segment Piecewise Linear Nonlinearities", on python-control.

The package is a house of layers, one folder each (ARCHITECTURE.md), from the
actuator models up: ``nonlinearity``, ``params``, ``signals``, ``blocks``,
``compensators``, ``loops``, ``analysis``, ``simulation``, ``studies``,
``reproduction``. Its public names are those of its layers' faces: the
``__all__`` of each folder's ``__init__`` (and of ``errors``), listed there
once and read here (:data:`FACES`).

The package is lazy (PEP 562): ``import pwlcomp`` imports none of its layers,
and ``pwlcomp.X`` (or ``from pwlcomp import X``) imports the one layer that
offers ``X`` on first use. So ``import pwlcomp`` and ``pwlcomp --help`` do not
pay for python-control, which imports ``matplotlib.pyplot`` and scipy.signal
(about 1 s); ``pwlcomp.PaperConfig()`` does not import them either. A layer
(``pwlcomp.simulation``) is imported on attribute access too.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
from typing import TYPE_CHECKING

from . import _mpl
from ._version import __version__ as __version__

#: the layers whose ``__all__`` make the package's public names, in this order
FACES = ("nonlinearity", "params", "signals", "blocks", "compensators", "loops",
         "analysis", "simulation", "identification", "studies", "export", "errors")


#: a layer's ``__all__ = [...]`` (a list of string literals: tests/test_import.py checks
#: that this reading agrees with the layer's own ``__all__``)
_ALL = re.compile(r"^__all__ = \[([^\]]*)\]", re.MULTILINE)


def _faces() -> dict[str, str]:
    """``{public name: layer}``, read from each layer's ``__all__`` without importing it
    (a regular expression, not ``ast``: ``import pwlcomp`` stays at 10 ms)."""
    here = os.path.dirname(__file__)
    exports: dict[str, str] = {}
    for face in FACES:
        path = os.path.join(here, face, "__init__.py")
        if not os.path.isfile(path):
            path = os.path.join(here, f"{face}.py")
        with open(path, encoding="utf-8") as f:
            found = _ALL.search(f.read())
        if found is None:
            raise ImportError(f"pwlcomp: {path} has no __all__ = [...] list")
        for name in re.findall(r"[\"']([A-Za-z_]\w*)[\"']", found.group(1)):
            if name in exports:
                raise ImportError(f"pwlcomp: {name!r} is public in both "
                                  f"{exports[name]!r} and {face!r}")
            exports[name] = face
    return exports


#: public name -> the layer that offers it (imported on first access)
_EXPORTS = _faces()

#: the public API: every layer's ``__all__``
__all__ = list(_EXPORTS)

if TYPE_CHECKING:  # what type checkers and IDEs see: each face's __all__
    from .analysis import *  # noqa: F403
    from .blocks import *  # noqa: F403
    from .compensators import *  # noqa: F403
    from .errors import *  # noqa: F403
    from .export import *  # noqa: F403
    from .identification import *  # noqa: F403
    from .loops import *  # noqa: F403
    from .nonlinearity import *  # noqa: F403
    from .params import *  # noqa: F403
    from .signals import *  # noqa: F403
    from .simulation import *  # noqa: F403
    from .studies import *  # noqa: F403

# matplotlib refuses to import under an invalid MPLBACKEND, and python-control
# imports it: import it now without the variable if it is invalid (cheap
# otherwise; pwlcomp draws on the Agg canvas whatever the backend)
_mpl.tolerate_bad_backend()


def __getattr__(name: str):
    """Import the layer behind a public name (or a layer itself) on first access."""
    module = _EXPORTS.get(name)
    if module is None:
        if name.startswith("_") or importlib.util.find_spec(f"{__name__}.{name}") is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        return importlib.import_module(f".{name}", __name__)  # a layer: pwlcomp.simulation
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    _mpl.warn_if_ignored(stacklevel=2)  # at the caller's line
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
