"""A stop that the command line was asked for (Ctrl-C, SIGTERM), kept as a flag.

The command line's signal handler raises ``KeyboardInterrupt`` where the signal lands. If it
lands inside a C callback (numba loading or compiling a function calls back into Python
through ctypes), Python prints the exception as "ignored" and carries on: the interrupt is
lost, and a study would run to its end and write its files. The handler therefore also sets
this flag, and the long-running loops (:func:`pwlcomp.studies.pool.map_jobs`, before each job
and after each result) and the command line (before writing its files) :func:`check` it.
"""

from __future__ import annotations

__all__ = ["request", "clear", "check", "requested"]

_flag = [False]


def request() -> None:
    """Ask the running command to stop (from a signal handler)."""
    _flag[0] = True


def clear() -> None:
    """Forget a stop asked for before (at the start and the end of a command)."""
    _flag[0] = False


def requested() -> bool:
    """Whether a stop was asked for and not yet cleared.

    Returns
    -------
    bool

    Examples
    --------
    >>> clear(); request(); requested()
    True
    >>> clear(); requested()
    False
    """
    return _flag[0]


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a stop was asked for.

    Raises
    ------
    KeyboardInterrupt
        If :func:`request` was called since the last :func:`clear`.
    """
    if _flag[0]:
        raise KeyboardInterrupt
