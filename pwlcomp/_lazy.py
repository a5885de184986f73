"""A layer that imports its modules only when one of its names is first used (PEP 562).

``export/`` and ``identification/`` describe their command-line arguments without
importing python-control or numpy: their ``__init__`` maps each name to the module
that defines it and takes its ``__getattr__`` and ``__dir__`` from :func:`lazy_names`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

__all__ = ["lazy_names"]


def lazy_names(package: str, exports: dict[str, str],
               namespace: dict) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a lazy package.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict
        ``{name: module of the package that defines it}``.
    namespace : dict
        The package's ``globals()``: a name, once imported, is stored there, so the
        next access is a plain attribute.

    Returns
    -------
    (callable, callable)
        ``__getattr__(name)`` (``AttributeError`` for a name not in ``exports``) and
        ``__dir__()``.

    Examples
    --------
    >>> ns = {}
    >>> getattr_, dir_ = lazy_names("pwlcomp", {"rms": "studies.measure"}, ns)
    >>> getattr_("rms").__name__, "rms" in dir_()
    ('rms', True)
    """

    def __getattr__(name: str):
        """Import the module behind ``name`` on first access."""
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
