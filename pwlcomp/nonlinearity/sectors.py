"""The sector of a static piecewise-linear map: pure functions of its kernel arrays.

The circle and Popov criteria (:mod:`pwlcomp.analysis.absolute`) need
``k1 <= P(σ)/σ <= k2`` for ``σ ≠ 0``. On each segment ``P(σ)/σ = m + c/σ``
is monotone, so the extremes are at the knots, at ``0±`` (the slopes next to
zero) and at ``±∞`` (the outer slopes): :func:`map_sector`. It can be
narrower than the range of the slopes (a steep stretch away from zero is
diluted); for the paper's map both are ``[0.5, 2]``.

Like :mod:`pwlcomp.nonlinearity.descfcn` this sits below :mod:`pwlcomp.nonlinearity`: it
knows kernel arrays, not actuator classes, so
:meth:`pwlcomp.Nonlinearity.sector` is a one-line call.
"""

from __future__ import annotations

import math

import numpy as np

from .descfcn import check_kernel_arrays
from .kernels import pwl_map

__all__ = ["map_sector", "zero_interval"]


def map_sector(knots, values, slopes) -> tuple[float, float]:
    """The sector ``[k1, k2]`` of ``P(σ)/σ`` (``σ ≠ 0``) of a piecewise-linear map.

    Parameters
    ----------
    knots, values, slopes : sequence of float
        The kernel arrays (``Nonlinearity.kernel()``: knots, the map at the
        knots, the segment slopes); the map must satisfy ``P(0) = 0``.

    Returns
    -------
    (float, float)
        ``k1 = inf P(σ)/σ`` and ``k2 = sup P(σ)/σ``.

    Raises
    ------
    ValueError
        If ``P(0) != 0``, if ``P(σ)/σ`` is negative somewhere (no sector
        ``[k1, k2]`` with ``k1 >= 0``), or if the map is identically zero
        (``k2 = 0``: the loop is open, there is no sector to speak of).

    Examples
    --------
    >>> map_sector((-0.6, 0.0, 0.7), (-0.42, 0.0, 0.7), (0.5, 0.7, 1.0, 2.0))
    (0.5, 2.0)
    >>> map_sector((-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0, 0.0))   # saturation
    (0.0, 1.0)

    A steep stretch away from zero is diluted: the slopes span [1, 5], the
    sector only [1, P(0.6)/0.6]:

    >>> k1, k2 = map_sector((0.5, 0.6), (0.5, 1.0), (1.0, 5.0, 1.0))
    >>> k1, round(k2, 6)
    (1.0, 1.666667)
    """
    c, v, m = check_kernel_arrays(knots, values, slopes)
    p0 = float(pwl_map(0.0, c, v, m)) if c.size else 0.0
    if abs(p0) > 1e-12 * (1.0 + float(np.max(np.abs(v))) if v.size else 1.0):
        raise ValueError(f"the map must satisfy P(0) = 0 to lie in a sector, got P(0) = {p0!r}")
    j0r = int(np.searchsorted(c, 0.0, side="right"))   # segment just right of 0
    j0l = int(np.searchsorted(c, 0.0, side="left"))    # segment just left of 0
    ratios = [m[0], m[-1], m[j0r], m[j0l]]
    ratios += [float(vk / ck) for vk, ck in zip(v, c, strict=True) if ck != 0.0]
    k1, k2 = float(min(ratios)), float(max(ratios))
    if k1 < 0.0:
        raise ValueError(
            f"P(σ)/σ takes the negative value {k1!r}: the map lies in no sector [k1, k2] "
            "with k1 >= 0"
        )
    if k2 == 0.0:
        raise ValueError("the map is identically zero (slope 0 everywhere): the loop is "
                         "open, there is no sector")
    return k1, k2


def zero_interval(knots, slopes) -> list[float] | None:
    """The stretch ``[a, b]`` around 0 on which the map is zero, or ``None``.

    ``None`` when a segment next to zero has a nonzero slope on both sides
    (``σ P(σ) > 0`` for every ``σ ≠ 0``: the *open* sector of Popov's
    critical case). An end may be infinite (``P = max(u, 0)``: ``[-inf, 0]``).

    Parameters
    ----------
    knots, slopes : sequence of float
        The kernel arrays (increasing knots, ``len(knots) + 1`` slopes) of a
        map with ``P(0) = 0``.

    Returns
    -------
    list of float or None

    Examples
    --------
    >>> zero_interval((-0.15, 0.2), (1.0, 0.0, 1.0))     # a dead zone
    [-0.15, 0.2]
    >>> zero_interval((-1.0, 1.0), (0.0, 1.0, 0.0)) is None   # a saturation
    True
    """
    c = np.asarray(knots, dtype=float)
    m = np.asarray(slopes, dtype=float)
    jr = int(np.searchsorted(c, 0.0, side="right"))
    jl = int(np.searchsorted(c, 0.0, side="left"))
    right, left = m[jr], m[jl]
    if right != 0.0 and left != 0.0:
        return None
    edges = np.concatenate(([-math.inf], c, [math.inf]))
    a = float(edges[jl]) if left == 0.0 else 0.0
    b = float(edges[jr + 1]) if right == 0.0 else 0.0
    return [a, b]
