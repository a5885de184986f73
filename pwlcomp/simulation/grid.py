"""The output grid of a run: equally spaced for a continuous loop, the samples of a sampled one."""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import _validate as _v
from ..errors import OutputGridWarning
from .guard import (
    DEFAULT_DT,
)

__all__ = ["MAX_SAMPLES", "time_grid", "sample_grid"]


#: most output samples a run may ask for (61 states x 1e6 samples = 0.5 GB)
MAX_SAMPLES = 1_000_000


def time_grid(duration, dt=None) -> np.ndarray:
    """The output grid ``0, ..., duration``, equally spaced (the same for every mode).

    The grid always ends at ``duration``, with ``round(duration / dt)``
    intervals. When ``dt`` does not divide ``duration`` the spacing is
    therefore ``duration / round(duration / dt)``, not ``dt``: for a ``dt``
    given explicitly that is said in an :class:`~pwlcomp.OutputGridWarning`
    naming the spacing used (``dt = 0.03`` on 20 s: 667 samples spaced
    0.029985 s). The default spacing :data:`~pwlcomp.simulation.guard.DEFAULT_DT` is
    rounded the same way without a word (nobody asked for it).

    Parameters
    ----------
    duration : float
        End of the grid (s), ``> 0``.
    dt : float, optional
        The spacing asked for (s), ``0 < dt <= duration``;
        :data:`~pwlcomp.simulation.guard.DEFAULT_DT` by default.

    Returns
    -------
    numpy.ndarray
        ``n + 1`` times from 0 to ``duration`` with ``n = round(duration /
        dt)`` (at least 1).

    Raises
    ------
    ValueError, TypeError
        For a non-positive or non-finite ``duration`` or ``dt``, ``dt >
        duration``, or more than :data:`MAX_SAMPLES` samples.

    Warns
    -----
    OutputGridWarning
        When an explicit ``dt`` does not divide ``duration`` (to 1e-9 of a
        sample).

    Examples
    --------
    >>> time_grid(1.0, 0.25).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    return _time_grid(duration, dt, stacklevel=3)


def _time_grid(duration, dt, stacklevel):
    asked = dt is not None
    duration = _v.real("duration", duration, positive=True)
    dt = _v.real("dt", DEFAULT_DT if dt is None else dt, positive=True)
    if dt > duration:
        raise ValueError(f"dt must be <= duration, got dt = {dt!r} > {duration!r}")
    ratio = duration / dt  # inf for a subnormal dt: compare before int() overflows
    if not ratio + 1 <= MAX_SAMPLES:
        raise ValueError(
            f"duration / dt = {duration!r} / {dt!r} asks for {_count(ratio + 1)} output "
            "samples; at most "
            f"{MAX_SAMPLES} (use a larger dt or a shorter duration)")
    n = max(1, int(round(ratio)))
    if asked and abs(ratio - n) > 1e-9 * max(1.0, ratio):
        warnings.warn(f"dt = {dt!r} does not divide duration = {duration!r}: the output grid "
                      f"has {n + 1} samples spaced {duration / n:.6g} s (it ends at the "
                      "duration); give a dt that divides it to get exactly that spacing",
                      OutputGridWarning, stacklevel=stacklevel)
    return np.linspace(0.0, duration, n + 1)


def _count(n: float) -> str:
    """A sample count for a message: exact when it is an integer a float holds."""
    if n < 1e15:
        return f"{int(round(n))}"
    return f"{n:.3g}" if math.isfinite(n) else "more than 1e308"


def _grid(cfg, duration, dt):
    """The output grid: :func:`time_grid`, or a sampled loop's sample instants."""
    if not cfg.sampled:
        return _time_grid(duration, dt, stacklevel=4)  # a warning points at simulate's caller
    Ts = cfg.sampling.Ts
    if dt is not None and _v.real("dt", dt, positive=True) != Ts:
        raise ValueError(f"dt must be None or sampling.Ts = {Ts!r} for a sampled loop (it is "
                         f"reported at its sample instants), got {dt!r}")
    duration = _v.real("duration", duration, positive=True)
    if not duration / Ts + 1 <= MAX_SAMPLES:  # before sample_grid's int() can overflow
        raise ValueError(f"duration / sampling.Ts = {duration!r} / {Ts!r} asks for "
                         f"{_count(duration / Ts + 1)} samples; at most {MAX_SAMPLES}")
    t = sample_grid(duration, Ts)
    if len(t) > MAX_SAMPLES:
        raise ValueError(f"duration / sampling.Ts = {duration!r} / {Ts!r} asks for {len(t)} "
                         f"samples; at most {MAX_SAMPLES}")
    return t


def sample_grid(duration: float, Ts: float) -> np.ndarray:
    """The sample instants ``0, Ts, ..., duration`` (``duration`` a whole number of samples).

    Parameters
    ----------
    duration : float
        Simulated time (s); must be a whole multiple of ``Ts`` (to 1e-9 of a
        sample), or it is refused: rounding it silently would run a different
        experiment than asked for.
    Ts : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        ``k Ts`` for ``k = 0 ... N``.

    Raises
    ------
    ValueError
        If ``Ts > duration`` or ``duration / Ts`` is not a whole number.

    Examples
    --------
    >>> sample_grid(0.003, 0.001)
    array([0.   , 0.001, 0.002, 0.003])
    """
    if Ts > duration:
        raise ValueError(f"sampling.Ts = {Ts!r} must be <= duration = {duration!r}")
    n = duration / Ts
    N = round(n)
    if abs(n - N) > 1e-9 * max(1.0, n):
        below, above = (math.floor(n), math.floor(n) + 1)
        raise ValueError(
            f"duration = {duration!r} is not a whole number of samples of Ts = {Ts!r} "
            f"({n:.12g} samples); use duration = {_digits(below * Ts)} or "
            f"{_digits(above * Ts)}, or Ts = {_digits(duration / N)} "
            f"(duration / {N}){_float32_hint(Ts)}")
    return np.arange(N + 1) * Ts


def _digits(x: float) -> str:
    """``x`` to 12 significant digits: close enough to pass the 1e-9 whole-number check,
    and never the value it replaces printed as itself (``:g`` printed 20.00000095 as 20)."""
    return f"{x:.12g}"


def _float32_hint(Ts: float) -> str:
    """A Ts that is a float32's rounding of a short decimal (``np.float32(1e-3)``)."""
    short = float(f"{Ts:.7g}")
    if short != Ts and float(np.float32(short)) == Ts:
        return (f"; Ts = {Ts!r} is {short:g} rounded to float32 (numpy.float32): pass "
                f"Ts = {short:g} as a Python float")
    return ""
