"""matplotlib under a bad ``MPLBACKEND``: pwlcomp does not need a backend at all.

pwlcomp draws every figure on the Agg canvas of a ``matplotlib.figure.Figure``
(never through pyplot), so the backend chosen by ``MPLBACKEND`` does not
matter to it. But ``import matplotlib`` raises ``ValueError`` for a value it
does not know, and python-control imports matplotlib (pyplot, even) as it is
imported: ``MPLBACKEND=nonsense`` would make every pwlcomp command fail. So,
when ``import pwlcomp`` finds ``MPLBACKEND`` set to a value that is not one of
matplotlib's built-in backends, it imports matplotlib at once and, if the
import fails on that value, imports it again with the variable hidden (it is
put back for other programs); a :class:`~pwlcomp.PwlcompWarning` then says
that the value was ignored. With ``MPLBACKEND`` unset or a known backend
nothing is imported here.
"""

from __future__ import annotations

import os
import sys
import warnings

__all__ = ["tolerate_bad_backend", "warn_if_ignored", "ignored_backend"]

#: matplotlib's built-in backends (lower case): such a value needs no check
_BUILTIN = frozenset((
    "agg", "cairo", "pdf", "pgf", "ps", "svg", "template", "gtk3agg", "gtk3cairo",
    "gtk4agg", "gtk4cairo", "macosx", "nbagg", "notebook", "qtagg", "qtcairo", "qt5agg",
    "qt5cairo", "tkagg", "tkcairo", "webagg", "wx", "wxagg", "wxcairo", "inline",
))

#: the MPLBACKEND value that matplotlib refused and pwlcomp ignored, or None
ignored_backend: str | None = None
_warned = False


def tolerate_bad_backend() -> None:
    """Import matplotlib now if ``MPLBACKEND`` holds a value it may refuse (see above)."""
    global ignored_backend
    value = os.environ.get("MPLBACKEND")
    if (not value or "matplotlib" in sys.modules or value.lower() in _BUILTIN
            or value.startswith("module://")):
        return
    try:
        import matplotlib  # noqa: F401, PLC0415 - validates MPLBACKEND
        return
    except ValueError as exc:
        if "backend" not in str(exc):
            raise
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        del sys.modules[name]  # the failed import's half-made modules
    del os.environ["MPLBACKEND"]
    try:
        import matplotlib  # noqa: F401, PLC0415
    finally:
        os.environ["MPLBACKEND"] = value
    ignored_backend = value


def warn_if_ignored(stacklevel: int = 2) -> None:
    """Say once (a :class:`~pwlcomp.PwlcompWarning`) that ``MPLBACKEND`` was ignored.

    Called on first use of the package (not while it is being imported, where
    the command line could not show it as its usual one line).

    Parameters
    ----------
    stacklevel : int
        Passed to ``warnings.warn`` (the caller's line).
    """
    global _warned
    if ignored_backend is None or _warned:
        return
    _warned = True
    from .errors import PwlcompWarning  # noqa: PLC0415

    warnings.warn(f"MPLBACKEND={ignored_backend!r} is not a matplotlib backend; ignored "
                  "(pwlcomp draws on matplotlib's Agg canvas, whatever the backend)",
                  PwlcompWarning, stacklevel=stacklevel + 1)
