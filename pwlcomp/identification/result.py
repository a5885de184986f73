"""What :func:`~pwlcomp.identification.identify_actuator` returns: :class:`ActuatorFit`,
and the warnings that say what the data do not identify."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

__all__ = ["ActuatorFit", "coverage_warnings", "weak_kink_warnings"]


@dataclass(frozen=True)
class ActuatorFit:
    """An actuator map fitted to a log, with what the data do and do not say about it.

    Parameters
    ----------
    actuator : Nonlinearity
        The fitted map (a :class:`~pwlcomp.PiecewiseLinear`, :class:`~pwlcomp.DeadZone`
        or :class:`~pwlcomp.Saturation`), ``P(0) = 0``; ``PaperConfig(actuator=...)``
        takes it.
    kind : str
        Its class name.
    segments : int
        Its number of linear segments.
    breakpoints : tuple of float
        Its breakpoints (a dead zone's edges, a saturation's limits).
    slopes : tuple of float
        Its slopes, one more than breakpoints (``0`` where the kind is flat).
    covered : tuple of float
        ``(min u, max u)`` of the data: nothing outside is identified.
    breakpoint_stderr, slope_stderr : tuple of float
        Standard errors (``nan``: fixed by the kind; ``inf``: not identified).
    rms_residual : float
        Root mean square of ``T - P(u)`` over the samples fitted.
    bic : dict
        ``{segments: BIC}`` of the piecewise-linear fit of every count tried.
    kind_bic : dict
        ``{"DeadZone": BIC, "Saturation": BIC}`` of those kinds where they were
        fitted (absent where the data do not reach beyond their edges).
    warnings : tuple of str
        What the result does not identify (the range beyond ``covered``, weak kinks,
        the scale of a speed-only fit), one sentence each.
    reconstruction : str
        Where ``T`` came from: ``"measured"``, ``"zoh"`` (the exact zero-order-hold
        inverse of the plant) or ``"derivative"`` (a zero-phase smoothing derivative).
    samples : int
        The ``(u, T)`` pairs fitted.
    seed : int
        The seed of the breakpoint search.
    """

    actuator: Any
    kind: str
    segments: int
    breakpoints: tuple[float, ...]
    slopes: tuple[float, ...]
    covered: tuple[float, float]
    breakpoint_stderr: tuple[float, ...]
    slope_stderr: tuple[float, ...]
    rms_residual: float
    bic: dict[int, float] = field(default_factory=dict)
    kind_bic: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    reconstruction: str = "measured"
    samples: int = 0
    seed: int = 0

    def to_dict(self) -> dict:
        """Every field as plain data (JSON-ready: ``nan`` and ``inf`` stay floats).

        Returns
        -------
        dict
            The fields by name; ``actuator`` as its ``to_dict()`` (``kind`` and
            fields), ``bic``'s keys as strings.
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "actuator":
                value = value.to_dict()
            elif f.name == "bic":
                value = {str(k): v for k, v in value.items()}
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out

    def summary(self, warnings: bool = True) -> str:
        """A few lines for a terminal: the map, its standard errors and the warnings.

        Parameters
        ----------
        warnings : bool
            Whether to add the fit's ``warnings``, one line each.

        Returns
        -------
        str
        """
        lines = [f"{self.kind}, {self.segments} segment(s), from {self.samples} samples "
                 f"(T {self.reconstruction}); u covered: [{self.covered[0]:.4g}, "
                 f"{self.covered[1]:.4g}]; rms residual {self.rms_residual:.3g}"]
        lines.append("  breakpoints: " + (", ".join(
            _pm(b, e) for b, e in zip(self.breakpoints, self.breakpoint_stderr,
                                                  strict=True)) or "none"))
        lines.append("  slopes:      " + ", ".join(
            _pm(s, e) for s, e in zip(self.slopes, self.slope_stderr, strict=True)))
        if warnings:
            lines += [f"  warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def _pm(value: float, e: float) -> str:
    """``value ± e``; ``(fixed)`` for a value the kind fixes, ``± inf`` for one not identified."""
    if math.isnan(e):
        return f"{value:.4f} (fixed)"
    return f"{value:.4f} ± " + ("inf" if math.isinf(e) else f"{e:.2g}")


def coverage_warnings(covered, slopes) -> list[str]:
    """What lies outside the data: the two ends, and ``u = 0`` if not reached.

    Parameters
    ----------
    covered : tuple of float
        ``(min u, max u)`` of the data.
    slopes : sequence of float
        The map's slopes (the outer ones are extrapolated).

    Returns
    -------
    list of str

    Examples
    --------
    >>> coverage_warnings((-1.07, 0.7048), (0.5, 0.7, 1.0))[1]
    'u above 0.705 is not identified (the largest u in the data): the map extrapolates its \
last slope, 1, there'
    """
    lo, hi = covered
    out = [f"u below {lo:.3g} is not identified (the smallest u in the data): the map "
           f"extrapolates its first slope, {slopes[0]:.4g}, there",
           f"u above {hi:.3g} is not identified (the largest u in the data): the map "
           f"extrapolates its last slope, {slopes[-1]:.4g}, there"]
    if not lo <= 0 <= hi:
        out.append(f"the data do not reach u = 0 (u in [{lo:.3g}, {hi:.3g}]): P(0) = 0 is "
                   "assumed, not measured")
    return out


def weak_kink_warnings(breakpoints, stderr, covered) -> list[str]:
    """A kink whose standard error exceeds its distance to a neighbour is weak.

    The neighbours of a breakpoint are the breakpoints beside it, and the ends of the
    covered range for the outer ones.

    Parameters
    ----------
    breakpoints : sequence of float
        Increasing.
    stderr : sequence of float
        Their standard errors (``inf``: not identified at all).
    covered : tuple of float
        ``(min u, max u)`` of the data.

    Returns
    -------
    list of str

    Examples
    --------
    >>> weak_kink_warnings([0.0, 0.5], [0.01, 0.3], (-1.0, 0.6))
    ['breakpoint 1 at 0.5 is weak: its standard error 0.3 exceeds its distance 0.1 to the \
end of the data']
    """
    b = np.asarray(breakpoints, dtype=float)
    edges = np.concatenate(([covered[0]], b, [covered[1]]))
    out = []
    for i, (x, e) in enumerate(zip(b, stderr, strict=True)):
        left, right = x - edges[i], edges[i + 2] - x
        dist = min(left, right)
        if e > dist:
            which = ("the end of the data" if (i == 0 and left <= right)
                     or (i == len(b) - 1 and right < left) else "the next breakpoint")
            out.append(f"breakpoint {i} at {x:.4g} is weak: its standard error {e:.2g} exceeds "
                       f"its distance {dist:.2g} to {which}")
    return out
