"""Least-squares fits of the three actuator kinds to ``(u, T)`` samples, and their BIC.

Every model passes through the origin (``P(0) = 0``, as pwlcomp's actuators do):

* a continuous piecewise-linear map of ``K`` segments, ``P(u) = Σ_j s_j L_j(u)`` with
  ``L_j(u)`` the signed length of ``[0, u]`` inside segment ``j``: linear in the
  slopes ``s_j >= 0`` for given breakpoints (non-negative least squares), so the
  breakpoints are searched (a grid, coordinate descent from a greedy start and from
  seeded random starts) and then polished together with the slopes
  (``scipy.optimize.least_squares``, analytic Jacobian);
* a dead zone ``DeadZone(left, right, slope_left, slope_right)``: flat between its
  edges; each edge is a one-dimensional search on its own side of zero;
* a saturation ``Saturation(lower, upper)``: ``clip(u, lower, upper)``, unit slope
  between the limits (pwlcomp's saturation has no slope parameter).

(The last two live in :mod:`~pwlcomp.identification.zones`.) A breakpoint is only
ever placed inside the data: at least :func:`min_points` samples lie beyond the outer
ones and between any two. The BIC is ``n ln(RSS/n) + k ln n``
with ``k = 2K`` for ``K`` segments (``K`` slopes, ``K - 1`` breakpoints and the noise
variance), 5 for a dead zone and 3 for a saturation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .nnls import nnls_batch

__all__ = ["Candidate", "segment_basis", "map_values", "fit_piecewise", "bic", "min_points",
           "stderr", "jacobian", "rss_floor"]

#: grid points for the breakpoint search: this many quantiles of u and as many even steps
GRID_POINTS = 120
#: random starts of the breakpoint search, per segment count (besides the greedy one)
RANDOM_STARTS = 6
#: coordinate-descent sweeps at most
MAX_SWEEPS = 8
#: distinct values of u required in every region between breakpoints (a slope and a check)
MIN_LEVELS = 3
#: a breakpoint this close to 0 (a share of the range of u) is a kink at the origin, whose
#: standard errors are the larger of its two sides (1000 times the polish's xtol)
AT_ZERO = 1e-9


@dataclass(frozen=True)
class Candidate:
    """One fitted model: its kind, breakpoints, slopes and how well it fits.

    Parameters
    ----------
    kind : str
        ``"PiecewiseLinear"``, ``"DeadZone"`` or ``"Saturation"``.
    breakpoints : tuple of float
        Increasing; the dead zone's edges, the saturation's limits.
    slopes : tuple of float
        ``len(breakpoints) + 1`` slopes (``0`` where the kind is flat).
    rss : float
        Residual sum of squares.
    n : int
        Samples fitted.
    k : int
        Parameters counted by the BIC (the noise variance included).
    breakpoint_stderr, slope_stderr : tuple of float
        Standard errors from the Jacobian at the optimum (``nan`` for a value the
        kind fixes, such as a saturation's unit slope).
    """

    kind: str
    breakpoints: tuple[float, ...]
    slopes: tuple[float, ...]
    rss: float
    n: int
    k: int
    breakpoint_stderr: tuple[float, ...]
    slope_stderr: tuple[float, ...]

    @property
    def segments(self) -> int:
        """The number of linear segments."""
        return len(self.slopes)

    @property
    def bic(self) -> float:
        """The Bayesian information criterion of the fit (see :func:`bic`)."""
        return bic(self.rss, self.n, self.k)


def bic(rss: float, n: int, k: int) -> float:
    """``n ln(RSS / n) + k ln n``, with RSS floored at ``1e-300`` (a noise-free fit).

    Parameters
    ----------
    rss : float
        Residual sum of squares.
    n : int
        Samples.
    k : int
        Parameters of the model.

    Returns
    -------
    float

    Examples
    --------
    >>> round(bic(2.0, 100, 4) - bic(2.0, 100, 2), 6) == round(2 * math.log(100), 6)
    True
    """
    return n * math.log(max(rss, 1e-300) / n) + k * math.log(n)


def rss_floor(y) -> float:
    """The smallest RSS told apart from a perfect fit: ``n (1e-9 max|y|)²``.

    Rounding leaves a noise-free fit an RSS of about ``n (1e-16 max|y|)²`` that more
    segments lower at random; below this floor every fit counts as exact, so the BIC's
    penalty then picks the fewest segments.

    Parameters
    ----------
    y : numpy.ndarray
        The outputs fitted.

    Returns
    -------
    float

    Examples
    --------
    >>> rss_floor(np.array([2.0, -1.0]))
    8e-18
    """
    return len(y) * (1e-9 * float(np.max(np.abs(y), initial=0.0))) ** 2


def min_points(n: int) -> int:
    """Samples required beyond an outer breakpoint and between two breakpoints.

    Parameters
    ----------
    n : int
        Samples in the data.

    Returns
    -------
    int
        ``max(5, ceil(0.005 n))``: 10 for 2000 samples.

    Examples
    --------
    >>> min_points(2000), min_points(100)
    (10, 5)
    """
    return max(5, math.ceil(0.005 * n))


def segment_basis(u, breakpoints) -> np.ndarray:
    """The columns ``L_j(u)``: the signed length of ``[0, u]`` inside segment ``j``.

    ``P(u) = segment_basis(u, b) @ slopes`` is the continuous piecewise-linear map
    through the origin with breakpoints ``b`` and those slopes.

    Parameters
    ----------
    u : array_like
        Inputs, shape ``(n,)``.
    breakpoints : array_like
        ``K - 1`` increasing breakpoints.

    Returns
    -------
    numpy.ndarray
        Shape ``(n, K)``.

    Examples
    --------
    >>> segment_basis([-2.0, 0.5, 3.0], [-1.0, 1.0]).tolist()
    [[-1.0, -1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 1.0, 2.0]]
    """
    u = np.asarray(u, dtype=float)
    edges = np.concatenate(([-np.inf], np.asarray(breakpoints, dtype=float), [np.inf]))
    lo, hi = edges[:-1], edges[1:]
    return np.clip(u[:, None], lo, hi) - np.clip(0.0, lo, hi)


def map_values(u, breakpoints, slopes) -> np.ndarray:
    """``P(u)`` of the map through the origin with these breakpoints and slopes.

    Parameters
    ----------
    u : array_like
        Inputs.
    breakpoints : array_like
        Increasing breakpoints.
    slopes : array_like
        One more slope than breakpoints.

    Returns
    -------
    numpy.ndarray

    Examples
    --------
    >>> map_values([1.0, -1.0], [-0.6, 0.0, 0.7], [0.5, 0.7, 1.0, 2.0]).round(6).tolist()
    [1.3, -0.62]
    """
    return segment_basis(u, breakpoints) @ np.asarray(slopes, dtype=float)


# ---------------------------------------------------------------------------
# the piecewise-linear map
# ---------------------------------------------------------------------------
class _Data:
    """The samples sorted by ``u``, their prefix sums, and the grid of breakpoints.

    A region between two breakpoints (or beyond the outer ones) must hold at least
    :func:`min_points` samples and :data:`MIN_LEVELS` distinct values of ``u`` (a
    staircase log has few levels, each many times).
    """

    def __init__(self, u, y):
        order = np.argsort(u, kind="stable")
        self.u, self.y = u[order], y[order]
        self.n = n = len(u)
        self.m = min_points(n)
        new = np.concatenate(([True], np.diff(self.u) > 0))
        self.levels = np.concatenate(([0], np.cumsum(new)))  # distinct values below rank r
        self.prefix = np.vstack([np.concatenate(([0.0], np.cumsum(c))) for c in (
            np.ones(n), self.u, self.u ** 2, self.y, self.u * self.y)])
        self.yy = float(self.y @ self.y)
        distinct = self.u[new]
        inner = distinct[MIN_LEVELS - 1: len(distinct) - MIN_LEVELS + 1]
        grid = np.concatenate((np.quantile(self.u, np.linspace(0, 1, GRID_POINTS)),
                               np.linspace(inner[0], inner[-1], GRID_POINTS),
                               (distinct[1:] + distinct[:-1]) / 2 if len(distinct) <= 400
                               else np.empty(0)))
        grid = np.unique(grid)
        rank = np.searchsorted(self.u, grid)
        ok = self._room(rank, 0) & self._room(self.n, rank)
        self.grid, self.rank = grid[ok], rank[ok]
        self.lo, self.hi = (float(self.grid[0]), float(self.grid[-1])) if ok.any() else (0, 0)

    def _room(self, upper, lower):
        """Whether the samples of ranks ``[lower, upper)`` are enough for a region."""
        upper, lower = np.asarray(upper), np.asarray(lower)
        return ((upper - lower >= self.m)
                & (self.levels[upper] - self.levels[lower] >= MIN_LEVELS))

    def admissible(self, ranks) -> bool:
        """Whether every region of these breakpoint ranks holds enough samples."""
        r = np.concatenate(([0], np.sort(ranks), [self.n]))
        return bool(np.all(self._room(r[1:], r[:-1])))

    def rank_of(self, b) -> np.ndarray:
        return np.searchsorted(self.u, np.asarray(b, dtype=float))


def _normal_equations(d: _Data, B: np.ndarray):
    """The Gram matrices ``AᵀA`` and ``Aᵀy`` of :func:`segment_basis`, for every row of
    breakpoints ``B`` (shape ``(J, K - 1)``, each row increasing) at once.

    On region ``t`` (between breakpoints ``t - 1`` and ``t``) column ``j`` of ``A`` is
    ``alpha[t, j] + (t == j) u``, so the sums need only the prefix sums of ``1, u, u²,
    y, u y`` at the breakpoints' ranks.
    """
    J, K = B.shape[0], B.shape[1] + 1
    R = np.concatenate((np.zeros((J, 1), int), np.searchsorted(d.u, B), np.full((J, 1), d.n)),
                       axis=1)
    S0, S1, S2, Sy, Suy = np.diff(d.prefix[:, R], axis=2)  # each (J, K): sums per region
    lo = np.concatenate((np.full((J, 1), -np.inf), B), axis=1)
    hi = np.concatenate((B, np.full((J, 1), np.inf)), axis=1)
    c = np.clip(0.0, lo, hi)
    t, j = np.arange(K)[:, None], np.arange(K)[None, :]
    alpha = np.where(t < j, (lo - c)[:, None, :], np.where(t > j, (hi - c)[:, None, :],
                                                          -c[:, None, :]))
    Ms = alpha * S1[:, :, None]
    G = np.einsum("jti,jt,jtk->jik", alpha, S0, alpha) + Ms + Ms.transpose(0, 2, 1)
    G[:, np.arange(K), np.arange(K)] += S2
    h = np.einsum("jti,jt->ji", alpha, Sy) + Suy
    return G, h


def _best_row(d: _Data, B: np.ndarray, bound: float = math.inf) -> tuple[int | None, float]:
    """The row of ``B`` (breakpoints, shape ``(J, K - 1)``) whose slopes ``>= 0`` leave the
    least RSS, and that RSS; ``(None, bound)`` if none is below ``bound``.

    The unconstrained least-squares RSS of a row is a lower bound of its constrained one,
    so non-negative least squares is solved only for rows whose unconstrained solution
    has a negative slope and whose bound is below ``bound``.
    """
    G, h = _normal_equations(d, B)
    try:
        S = np.linalg.solve(G, h[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        S = np.stack([np.linalg.lstsq(g, v, rcond=None)[0] for g, v in zip(G, h, strict=True)])
    rss = d.yy - 2 * np.einsum("ji,ji->j", S, h) + np.einsum("ji,jik,jk->j", S, G, S)
    redo = np.flatnonzero(np.any(S < 0, axis=1) & (rss < bound))
    if len(redo):
        X = nnls_batch(G[redo], h[redo], S[redo])
        S[redo] = X
        rss[redo] = (d.yy - 2 * np.einsum("ji,ji->j", X, h[redo])
                     + np.einsum("ji,jik,jk->j", X, G[redo], X))
    rss = np.where(np.any(S < 0, axis=1), np.inf, rss)
    k = int(np.argmin(rss))
    if rss[k] < bound:
        return k, max(float(rss[k]), 0.0)
    return None, bound


def _descend(d: _Data, idx: list[int]) -> tuple[list[int], float]:
    """Coordinate descent of the breakpoints over the grid (indices into ``d.grid``):
    each breakpoint in turn moves to the best grid point between its neighbours."""
    idx = sorted(idx)
    best = _rss(d, d.grid[idx])
    for _ in range(MAX_SWEEPS):
        moved = False
        for i in range(len(idx)):
            below = d.rank[idx[i - 1]] if i else 0
            above = d.rank[idx[i + 1]] if i + 1 < len(idx) else d.n
            cand = np.flatnonzero(d._room(d.rank, below) & d._room(above, d.rank))
            cand = cand[cand != idx[i]]
            if len(cand) == 0:
                continue
            B = np.repeat(d.grid[idx][None, :], len(cand), axis=0)
            B[:, i] = d.grid[cand]
            k, value = _best_row(d, B, best * (1 - 1e-12))
            if k is not None:
                best, idx[i], moved = value, int(cand[k]), True
        if not moved:
            break
    return idx, best


def jacobian(u, b, s) -> np.ndarray:
    """``d P / d (breakpoints, slopes)`` of :func:`map_values` at every sample.

    Parameters
    ----------
    u : numpy.ndarray
        Inputs, shape ``(n,)``.
    b : array_like
        ``K - 1`` increasing breakpoints.
    s : numpy.ndarray
        ``K`` slopes.

    Returns
    -------
    numpy.ndarray
        Shape ``(n, 2K - 1)``: the breakpoints' columns, then the slopes'.

    Examples
    --------
    >>> jacobian(np.array([-1.0, 1.0]), [0.5], np.array([1.0, 3.0])).tolist()
    [[-0.0, -1.0, 0.0], [-2.0, 0.5, 0.5]]
    """
    b = np.asarray(b, dtype=float)
    step = (u[:, None] > b).astype(float) - (0.0 > b).astype(float)
    db = step * (s[:-1] - s[1:])
    return np.hstack((db, segment_basis(u, b)))


def _rss(d: _Data, b) -> float:
    return _best_row(d, np.asarray(b, dtype=float)[None, :])[1]


def _refine(d: _Data, idx: list[int]) -> np.ndarray:
    """Each breakpoint off the grid: the profile RSS (slopes solved again) minimised over
    the span between its two neighbouring grid points, one breakpoint at a time, twice
    (to 1e-5 of that span: far below any breakpoint's standard error).

    The RSS is only piecewise smooth in a breakpoint (its curvature jumps at every sample),
    where a Gauss-Newton step often stalls; this one-dimensional search does not.
    """
    from scipy.optimize import minimize_scalar

    b = d.grid[idx].astype(float)
    for _ in range(2):
        for i, j in enumerate(idx):
            lo, hi = d.grid[max(j - 1, 0)], d.grid[min(j + 1, len(d.grid) - 1)]
            if i:
                lo = max(lo, b[i - 1])
            if i + 1 < len(b):
                hi = min(hi, b[i + 1])
            if not hi > lo:
                continue

            def cost(x, i=i):
                trial = b.copy()
                trial[i] = x
                return _rss(d, trial) if d.admissible(d.rank_of(trial)) else 2 * d.yy + 1

            res = minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-5 * (hi - lo)})
            if res.fun < cost(b[i]):
                b[i] = res.x
    return b


def _polish(d: _Data, b: np.ndarray) -> np.ndarray:
    """Breakpoints and slopes refined together; the start if that breaks the rules."""
    from scipy.optimize import least_squares

    K1 = len(b)
    if K1 == 0:
        return b
    s = _slopes(segment_basis(d.u, b), d.y)[0]
    lower = np.concatenate((np.full(K1, d.lo), np.zeros(len(s))))
    upper = np.concatenate((np.full(K1, d.hi), np.full(len(s), np.inf)))
    x0 = np.clip(np.concatenate((b, s)), lower, upper)
    res = least_squares(lambda x: map_values(d.u, x[:K1], x[K1:]) - d.y, x0,
                        jac=lambda x: jacobian(d.u, x[:K1], x[K1:]), bounds=(lower, upper),
                        method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                        max_nfev=100)
    new = np.sort(res.x[:K1])
    if d.admissible(d.rank_of(new)) and _rss(d, new) <= _rss(d, b):
        return new
    return b


def _random_start(d: _Data, count: int, rng) -> list[int] | None:
    for _ in range(50):
        idx = sorted(rng.choice(len(d.grid), size=count, replace=False).tolist())
        if d.admissible(d.rank[idx]):
            return idx
    return None


def _greedy_start(d: _Data, b) -> list[int] | None:
    """The grid indices of ``b`` plus the one new breakpoint that lowers the RSS most."""
    base = sorted(int(np.argmin(np.abs(d.grid - x))) for x in b)
    trials = [sorted(base + [j]) for j in range(len(d.grid)) if j not in base]
    trials = [t for t in trials if d.admissible(d.rank[t])]
    if not trials:
        return None
    k, _ = _best_row(d, d.grid[np.array(trials)])
    return None if k is None else trials[k]


def fit_piecewise(u, y, segments: int, *, rng, start=()) -> Candidate | None:
    """The continuous piecewise-linear map through the origin with ``segments`` segments.

    Parameters
    ----------
    u, y : numpy.ndarray
        Inputs and outputs, shape ``(n,)``, finite.
    segments : int
        The number of segments ``K >= 1``.
    rng : numpy.random.Generator
        Draws the random starts of the breakpoint search.
    start : sequence of float
        ``K - 2`` breakpoints (the fit with one segment fewer): the greedy start adds
        one breakpoint to them.

    Returns
    -------
    Candidate or None
        ``None`` when the data cannot hold ``K - 1`` breakpoints with enough samples
        around each.
    """
    d = _Data(u, y)
    count = segments - 1
    if count == 0:
        return _candidate(d, np.empty(0))
    if len(d.grid) == 0:
        return None
    starts = []
    greedy = _greedy_start(d, start) if len(start) == count - 1 else None
    if greedy is not None:
        starts.append(greedy)
    for _ in range(RANDOM_STARTS):
        idx = _random_start(d, count, rng)
        if idx is not None:
            starts.append(idx)
    if not starts:
        return None
    found = [_descend(d, idx) for idx in starts]
    idx, _ = min(found, key=lambda f: f[1])
    return _candidate(d, _polish(d, _refine(d, idx)))


def _slopes(A: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares slopes ``>= 0`` and the RSS, from the design matrix itself."""
    s, *_ = np.linalg.lstsq(A, y, rcond=None)
    if np.any(s < 0):
        from scipy.optimize import nnls

        s, _ = nnls(A, y)
    r = A @ s - y
    return s, float(r @ r)


def _candidate(d: _Data, b: np.ndarray) -> Candidate:
    """The fit at breakpoints ``b``, with standard errors; a kink whose slopes do not differ
    (to 1e-9 of the largest) is not identified at all: an infinite standard error."""
    A = segment_basis(d.u, b)
    s, rss = _slopes(A, d.y)
    rss = max(rss, rss_floor(d.y))
    scale = max(1e-300, float(np.max(np.abs(s))))
    free_s = s > 1e-12 * max(1.0, scale)
    keep = np.concatenate((np.ones(len(b), bool), free_s))
    # "at the origin": within AT_ZERO of the range (the polish stops at xtol 1e-12, so a
    # kink fitted at 0 lands anywhere in ~1e-13 .. 2e-12, with the CPU's BLAS kernels)
    at_zero = np.abs(b) <= AT_ZERO * max(1.0, d.hi - d.lo)
    # a kink at the origin moves one-sidedly (the segment through 0 changes with its sign):
    # the larger standard error of the two sides, whatever the sign rounding gave b
    se = np.max([stderr(jacobian(d.u, np.where(at_zero, side, b), s)[:, keep], rss, d.n)
                 for side in ((-1e-300, 1e-300) if at_zero.any() else (0.0,))], axis=0)
    b_se = np.where(np.abs(np.diff(s)) <= 1e-9 * scale, np.inf, se[:len(b)])
    s_se = np.full(len(s), np.nan)
    s_se[free_s] = se[len(b):]
    return Candidate("PiecewiseLinear", tuple(map(float, b)), tuple(map(float, s)), rss, d.n,
                     2 * len(s), tuple(map(float, b_se)), tuple(map(float, s_se)))


def stderr(J: np.ndarray, rss: float, n: int) -> np.ndarray:
    """Standard errors ``sqrt(diag(σ² (JᵀJ)⁻¹))``, ``σ² = RSS / (n - p)``.

    A parameter the samples do not inform (a zero column: a kink without a change of
    slope) has an infinite one, and so has every parameter when the rest is singular.

    Parameters
    ----------
    J : numpy.ndarray
        The Jacobian of the residuals, shape ``(n, p)``.
    rss : float
        Residual sum of squares.
    n : int
        Samples.

    Returns
    -------
    numpy.ndarray
        Shape ``(p,)``.

    Examples
    --------
    >>> x = np.linspace(-1, 1, 101)[:, None]     # a line through 0: se = σ / sqrt(Σx²)
    >>> bool(np.isclose(stderr(x, 100 * 0.01, 101)[0], 0.1 / np.sqrt(np.sum(x ** 2))))
    True
    """
    p = J.shape[1]
    se = np.full(p, np.inf)
    norms = np.sqrt(np.einsum("ij,ij->j", J, J))
    keep = norms > 0
    if not keep.any():
        return se
    Jn = J[:, keep] / norms[keep]
    JtJ = Jn.T @ Jn
    if np.linalg.cond(JtJ) > 1e12:
        return se
    sigma2 = rss / max(n - p, 1)
    se[keep] = np.sqrt(np.abs(np.diag(np.linalg.inv(JtJ))) * sigma2) / norms[keep]
    return se
