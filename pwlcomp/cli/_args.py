"""The command line's argument types and its argparse parser (one-line errors)."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Sequence
from pathlib import Path

__all__ = ["PROG", "UsageError", "MAX_WORKERS", "MAX_DELAY"]

PROG = "pwlcomp"


_EPILOG = (
    "exit status: 0 ok; 2 bad input (usage, config file, output path), with one line "
    "on stderr; 1 a simulation failed; 3 an internal error; 130 interrupted (Ctrl-C or "
    "SIGTERM)"
)


class UsageError(Exception):
    """A bad argument found after parsing (exit 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``pwlcomp simulate: error: argument ...``.

    A negative number in scientific notation (``--Ts -1e-3``) is a value, not an
    option (argparse's own rule knows ``-1`` and ``-0.5`` only, and said "expected at
    least one argument"), so that the argument's own check names it.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)

    def error(self, message):  # noqa: D401 - argparse API
        message = " ".join(str(message).split())
        self.exit(2, f"{self.prog}: error: {message}\n")


# ---------------------------------------------------------------------------
# argument types (their messages follow "argument --x: ")
# ---------------------------------------------------------------------------
def _duration(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(
            f"must be a positive, finite number of seconds, got {text!r}")
    return v


def _seconds_or_zero(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(
            f"must be a finite number of seconds >= 0 (0: no filter), got {text!r}")
    return v


def _samples(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of samples, got {text!r}") \
            from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


#: the most samples of computation delay (pwlcomp.params.sampling.MAX_DELAY, tested)
MAX_DELAY = 100


def _delay(text: str) -> int:
    v = _samples(text)
    if v > MAX_DELAY:
        raise argparse.ArgumentTypeError(f"must be in 0 ... {MAX_DELAY}, got {text!r}")
    return v


#: the most worker processes a command starts
MAX_WORKERS = 256


def _workers(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of processes, got {text!r}") \
            from None
    if not 0 <= v <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"must be in 0 ... {MAX_WORKERS} (0: every core), "
                                         f"got {text!r}")
    return v


def _folder(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got an empty string")
    return Path(text)


def _figure_path(text: str) -> Path:
    p = Path(text)
    fmt = p.suffix.lstrip(".").lower()
    from matplotlib.figure import Figure

    known = Figure().canvas.get_supported_filetypes()
    if not fmt:
        raise argparse.ArgumentTypeError(
            f"needs a file extension such as .png, got {text!r}")
    if fmt not in known:
        raise argparse.ArgumentTypeError(
            f"unsupported figure type {p.suffix!r}; use one of "
            f"{', '.join('.' + k for k in sorted(known))}")
    return p


class _Choices(Sequence):
    """``choices`` read from a pwlcomp module when argparse first needs them.

    ``pwlcomp --help`` then imports neither the loops (python-control, which
    imports matplotlib.pyplot) nor numba: a subcommand's choices are only
    read when that subcommand's arguments are checked or its help is shown.
    Set on the action after ``add_argument`` (which would format them at once).
    """

    def __init__(self, module: str, name: str, first: tuple = ()):
        self._where, self._first, self._items = (module, name), first, None

    def _get(self):
        if self._items is None:
            import importlib  # noqa: PLC0415

            module, name = self._where
            self._items = (*self._first,
                           *getattr(importlib.import_module(module, "pwlcomp"), name))
        return self._items

    def __getitem__(self, i):
        return self._get()[i]

    def __len__(self):
        return len(self._get())

    def __repr__(self):
        return repr(self._get())


def _choose(action, module, name, first=()):
    action.choices = _Choices(module, name, first)
    return action


def _solver_arguments(p) -> None:
    """``--backend`` and ``--method`` of the commands that simulate."""
    _choose(p.add_argument(
        "--backend", default="auto",
        help="simulation backend: 'fused' (compiled, fast) when it is available, "
             "else 'blocks' (python-control interconnection); default: %(default)s"),
        ".simulation.guard", "BACKEND_NAMES", ("auto",))
    _choose(p.add_argument("--method", default="auto", help="solver: 'auto' (the fused "
                           "backend's compiled BDF, LSODA for the blocks) or a solve_ivp "
                           "method (Radau or BDF for a very stiff loop); default: %(default)s"),
            ".simulation.guard", "METHODS")
