"""The dead zone and the saturation fitted to ``(u, T)`` samples: one edge on each side of zero.

``DeadZone(left, right, slope_left, slope_right)`` is flat between its edges, and
``Saturation(lower, upper)`` is ``clip(u, lower, upper)`` (unit slope between its limits:
pwlcomp's saturation has no slope parameter). Samples on either side of zero inform only
that side's edge, so each edge is a one-dimensional search (a grid, then a bounded scalar
minimisation around its best point), with at least :func:`~pwlcomp.identification.fit.min_points`
samples beyond it.
"""

from __future__ import annotations

import math

import numpy as np

from .fit import GRID_POINTS, Candidate, jacobian, min_points, rss_floor, stderr

__all__ = ["fit_dead_zone", "fit_saturation"]


def _side(u, y, sign) -> tuple[np.ndarray, np.ndarray]:
    """The samples on one side of zero, as ``|u|`` increasing and ``sign * y``."""
    keep = sign * u > 0
    v, z = sign * u[keep], sign * y[keep]
    order = np.argsort(v, kind="stable")
    return v[order], z[order]


def _edge_search(v, z, rss_of, m) -> float | None:
    """The edge ``e`` with at least ``m`` samples between 0 and it and ``m`` beyond it
    that minimises ``rss_of(e)``: a grid, then a bounded scalar search around its best."""
    from scipy.optimize import minimize_scalar

    if len(v) < 2 * m:
        return None
    lo, hi = float(v[m - 1]), float(v[len(v) - m])  # m samples inside, m beyond
    if not hi > lo:
        return None
    grid = np.unique(np.concatenate((np.linspace(lo, hi, GRID_POINTS),
                                     np.quantile(v[: len(v) - m + 1], np.linspace(0, 1, 60)))))
    grid = grid[(grid >= lo) & (grid <= hi)]
    costs = [rss_of(e) for e in grid]
    j = int(np.argmin(costs))
    a, b = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]
    if b > a:
        res = minimize_scalar(rss_of, bounds=(a, b), method="bounded",
                              options={"xatol": 1e-10 * max(1.0, hi)})
        if res.fun <= costs[j]:
            return float(res.x)
    return float(grid[j])


def _dead_zone_side(v, z, m):
    """Edge, slope, RSS of ``z = slope * max(v - edge, 0)`` on one side (or None)."""

    def slope_rss(e):
        x = np.maximum(v - e, 0.0)
        xx = x @ x
        s = max((x @ z) / xx, 0.0) if xx > 0 else 0.0
        r = s * x - z
        return s, float(r @ r)

    e = _edge_search(v, z, lambda e: slope_rss(e)[1], m)
    if e is None:
        return None
    s, rss = slope_rss(e)
    return e, s, rss


def _saturation_side(v, z, m):
    """Limit and RSS of ``z = min(v, limit)`` on one side (or None)."""

    def rss_of(e):
        r = np.minimum(v, e) - z
        return float(r @ r)

    e = _edge_search(v, z, rss_of, m)
    return None if e is None else (e, rss_of(e))


def fit_dead_zone(u, y) -> Candidate | None:
    """``DeadZone(left, right, slope_left, slope_right)`` fitted to the samples.

    Parameters
    ----------
    u, y : numpy.ndarray
        Inputs and outputs, shape ``(n,)``.

    Returns
    -------
    Candidate or None
        ``None`` without enough samples beyond an edge on either side of zero, or when a
        fitted slope is not positive (no dead zone to speak of).
    """
    n, m = len(u), min_points(len(u))
    sides = [_dead_zone_side(*_side(u, y, sign), m=m) for sign in (-1.0, 1.0)]
    if any(s is None or not s[1] > 0 for s in sides):
        return None
    (el, sl, rl), (er, sr, rr) = sides  # type: ignore[misc]
    rss = max(rl + rr + float(y[u == 0] @ y[u == 0]), rss_floor(y))
    b, s = np.array([-el, er]), np.array([sl, 0.0, sr])
    J = jacobian(u, b, s)[:, [0, 1, 2, 4]]  # the middle slope is fixed at 0
    se = stderr(J, rss, n)
    return Candidate("DeadZone", (-el, er), (sl, 0.0, sr), rss, n, 5,
                     (float(se[0]), float(se[1])), (float(se[2]), math.nan, float(se[3])))


def fit_saturation(u, y) -> Candidate | None:
    """``Saturation(lower, upper)`` (unit slope between the limits) fitted to the samples.

    Parameters
    ----------
    u, y : numpy.ndarray
        Inputs and outputs, shape ``(n,)``.

    Returns
    -------
    Candidate or None
        ``None`` without enough samples beyond a limit on either side of zero.
    """
    n, m = len(u), min_points(len(u))
    sides = [_saturation_side(*_side(u, y, sign), m=m) for sign in (-1.0, 1.0)]
    if any(s is None for s in sides):
        return None
    (el, rl), (er, rr) = sides  # type: ignore[misc]
    rss = max(rl + rr + float(y[u == 0] @ y[u == 0]), rss_floor(y))
    b, s = np.array([-el, er]), np.array([0.0, 1.0, 0.0])
    se = stderr(jacobian(u, b, s)[:, :2], rss, n)
    return Candidate("Saturation", (-el, er), (0.0, 1.0, 0.0), rss, n, 3,
                     (float(se[0]), float(se[1])), (math.nan, math.nan, math.nan))
