"""The fused backend's integrator: a compiled variable-order BDF over the whole run.

scipy.integrate.BDF's algorithm (the NDF formulas of Shampine & Reichelt,
a difference array, Newton's iteration, error estimate, order and step
selection), compiled together with the loop's right-hand side
(:func:`pwlcomp.simulation.fused.rhs._rhs_into`) so that no step returns to Python:
``solve_ivp`` costs some 30 µs of Python per step, the whole right-hand side
about 1 µs. What differs from scipy's, and why, is in :func:`_integrate`; the
convergence to LSODA at tight tolerances on every mode is tested
(``tests/simulation/test_fused.py``).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ..._jit import HAVE_NUMBA, njit_free
from ..guard import DIVERGENCE_LIMIT
from .rhs import _jac_columns, _rhs_into, _weight_columns

# error_model="numpy": a division by zero gives inf or NaN (which the integrator
# treats as a failed step) instead of raising ZeroDivisionError from compiled code
if HAVE_NUMBA:
    from numba import njit
else:  # pragma: no cover - numba is a dependency; without it this runs as numpy

    def njit(**_options):  # type: ignore[no-redef]
        return lambda func: func


__all__: list[str] = []

#: highest order of the BDF/NDF formulas
_MAX_ORDER = 5
#: Newton iterations per attempt (as scipy's BDF)
_NEWTON_MAXITER = 4
#: the NDF coefficients (Shampine & Reichelt, "The MATLAB ODE suite", 1997),
#: as in scipy.integrate.BDF: kappa, gamma_k = sum 1/j, alpha = (1 - kappa) gamma
_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
_GAMMA = np.concatenate(([0.0], np.cumsum(1.0 / np.arange(1, _MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERROR_CONST = _KAPPA * _GAMMA + 1.0 / np.arange(1, _MAX_ORDER + 2)
#: the LU of the iteration matrix is kept while h/alpha changes by less than this
#: share (LSODA's CCMAX), the correction scaled by 2/(1 + ratio) meanwhile
_LU_KEEP = 0.3
#: step factor after Newton failed with a fresh Jacobian (scipy: 0.5, LSODA: 0.25)
_NEWTON_CUT = 0.5
#: ... and the most the step may grow at its next change (scipy: 10)
_GROW_AFTER_FAIL = 10.0
_EPS = float(np.finfo(float).eps)
#: scipy's step safety factor, before its division by 2 * NEWTON_MAXITER + iterations
_SAFETY = 0.9 * (2 * _NEWTON_MAXITER + 1)
#: a Jacobian refreshed after a failed Newton attempt is taken at its last iterate
_JAC_AT_ITERATE = True
#: the weights' Jacobian columns are refreshed once this many steps old (LSODA's MSBP)
_JAC_AGE = 20
#: what _integrate reports in ``info`` (float64 entries, by name)
_INFO = IntEnum("_INFO", ["status", "t", "n_out", "steps", "t_prev", "t_stop", "nfev",
                          "njev", "npjev", "nlu", "nrej", "nfail"], start=0)
#: _integrate's status: finished, a state reached DIVERGENCE_LIMIT, step budget
#: spent, step size underflow (the solver could not go on), and the same where the
#: right-hand side was not finite
_OK, _DIVERGED, _BUDGET, _FAILED, _NONFINITE = 0, 1, 2, 3, 4
#: the integrator's integer state between steps (an int64 array, by name)
_IS = IntEnum("_IS", ["order", "n_equal", "refresh", "current_jac", "at_iterate", "jac_age",
                      "have_lu", "n_iter", "nonfinite"], start=0)
#: ... and its float state
_FS = IntEnum("_FS", ["h_abs", "h", "t_new", "c_lu", "grow_max", "err"], start=0)
_N_IS, _N_FS = len(_IS), len(_FS)

try:  # LAPACK's dgetrf as numba's own np.linalg binds it (a cacheable external call)
    from numba import types as _nbtypes
    from numba.np.linalg import _LAPACK

    _GETRF = _LAPACK().numba_xxgetrf(_nbtypes.float64)
    _HAVE_GETRF = True
except Exception:  # pragma: no cover - another numba: the plain loops below
    _GETRF = None
    _HAVE_GETRF = False


@njit_free(cache=True, error_model="numpy")
def _lu_factor(F, ipiv):
    """LU with partial pivoting of the matrix whose transpose ``F`` holds (in place).

    ``F`` is C-ordered, so it is the matrix in Fortran order: LAPACK's dgetrf
    factors it directly; ``ipiv`` gets its 1-based pivots. False if singular.
    """
    n = F.shape[0]
    if _HAVE_GETRF:
        return _GETRF(ord("d"), n, n, F.ctypes, n, ipiv.ctypes) == 0
    A = F.T  # pragma: no cover - the same algorithm, in loops
    for k in range(n):
        q = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[q, k]):
                q = i
        ipiv[k] = q + 1
        if A[q, k] == 0.0:
            return False
        if q != k:
            for j in range(n):
                A[k, j], A[q, j] = A[q, j], A[k, j]
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= A[i, k] * A[k, j]
    return True


@njit_free(cache=True, error_model="numpy")
def _lu_solve(F, ipiv, b):
    """Solve in place with the factors of :func:`_lu_factor` (``F[j, i]`` is entry (i, j))."""
    n = F.shape[0]
    for k in range(n):
        q = ipiv[k] - 1
        if q != k:
            b[k], b[q] = b[q], b[k]
    for j in range(n):                  # unit lower triangle, by columns
        bj = b[j]
        if bj != 0.0:
            for i in range(j + 1, n):
                b[i] -= F[j, i] * bj
    for j in range(n - 1, -1, -1):      # upper triangle, by columns
        b[j] /= F[j, j]
        bj = b[j]
        for i in range(j):
            b[i] -= F[j, i] * bj


@njit_free(cache=True, error_model="numpy")
def _max_norm(v, scale):
    """``max |v_i| / scale_i`` (LSODA's weighted max norm); NaN stays NaN."""
    m = 0.0
    for i in range(v.shape[0]):
        r = abs(v[i]) / scale[i]
        if not r <= m:
            m = r
    return m


@njit_free(cache=True, error_model="numpy")
def _max_abs(v):
    """``max |v_i|``; NaN if any entry is NaN."""
    m = 0.0
    for i in range(v.shape[0]):
        r = abs(v[i])
        if not r <= m:
            m = r
    return m


@njit_free(cache=True, error_model="numpy")
def _rescale(D, order, factor, R, tmp):
    """Change the step of the difference array ``D`` by ``factor`` (scipy's change_D).

    ``R`` is room for three ``(MAX_ORDER + 1)``-square matrices (compute_R's two and
    their product): the function makes no array, so that it compiles without numba's
    reference counting.
    """
    # R = compute_R(order, factor) @ compute_R(order, 1), as scipy.integrate.BDF
    k = order + 1
    U = R[1]
    RU = R[2]
    for which in range(2):
        M = R[0] if which == 0 else U
        fac = factor if which == 0 else 1.0
        for j in range(k):
            M[0, j] = 1.0
        for i in range(1, k):
            M[i, 0] = 0.0
            for j in range(1, k):
                M[i, j] = M[i - 1, j] * (i - 1 - fac * j) / i
    for i in range(k):
        for j in range(k):
            s = 0.0
            for m in range(k):
                s += R[0, i, m] * U[m, j]
            RU[i, j] = s
    n = D.shape[1]
    for j in range(k):
        for c in range(n):
            s = 0.0
            for m in range(k):
                s += RU[m, j] * D[m, c]
            tmp[j, c] = s
    for j in range(k):
        for c in range(n):
            D[j, c] = tmp[j, c]


@njit_free(cache=True, error_model="numpy")
def _initial_step(a, b, x, ext, t_hi, p, rtol, atol, max_step, f, f1, y, scale):
    """scipy's ``select_initial_step`` (RMS norms); leaves ``dx/dt`` at ``(a, x)`` in ``f``."""
    n = x.shape[0]
    _rhs_into(a, x, ext, t_hi, p, f)
    d0 = d1 = 0.0
    for i in range(n):
        scale[i] = atol + rtol * abs(x[i])
        d0 += (x[i] / scale[i]) ** 2
        d1 += (f[i] / scale[i]) ** 2
    d0, d1 = math.sqrt(d0 / n), math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, b - a)
    for i in range(n):
        y[i] = x[i] + h0 * f[i]
    _rhs_into(a + h0, y, ext, t_hi, p, f1)
    d2 = 0.0
    for i in range(n):
        d2 += ((f1[i] - f[i]) / scale[i]) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.5
    return min(100.0 * h0, h1, b - a, max_step)


@njit_free(cache=True, error_model="numpy")
def _predict(D, order, rtol, atol, y_pred, psi, scale):
    """The predictor ``sum D[:order+1]``, ``psi`` and the error scale at it."""
    for i in range(D.shape[1]):
        s = 0.0
        for k in range(order + 1):
            s += D[k, i]
        y_pred[i] = s
        s = 0.0
        for k in range(1, order + 1):
            s += D[k, i] * _GAMMA[k]
        psi[i] = s / _ALPHA[order]
        scale[i] = atol + rtol * abs(y_pred[i])


@njit_free(cache=True, error_model="numpy")
def _iteration_matrix(JT, c, F, ipiv):
    """Factor ``I - c J`` (its transpose in ``F``: see :func:`_lu_factor`)."""
    n = JT.shape[0]
    for j in range(n):
        for i in range(n):
            F[j, i] = -c * JT[j, i]
        F[j, j] += 1.0
    return _lu_factor(F, ipiv)


@njit_free(cache=True, error_model="numpy")
def _newton(t_new, ext, t_hi, p, y_pred, psi, c, corr, F, ipiv, scale, newton_tol, y, d, dy,
            f):
    """scipy's ``solve_bdf_system``: ``(outcome, iterations)``, the outcome 1 if it
    converged, 0 if not, -1 if the right-hand side or the correction was not
    finite; the solution in ``y``, its correction from the predictor in ``d``."""
    n = y.shape[0]
    for i in range(n):
        y[i] = y_pred[i]
        d[i] = 0.0
    dy_norm_old = -1.0
    rate = -1.0
    for it in range(_NEWTON_MAXITER):
        _rhs_into(t_new, y, ext, t_hi, p, f)
        finite = True
        for i in range(n):
            if not math.isfinite(f[i]):
                finite = False
            dy[i] = c * f[i] - psi[i] - d[i]
        if not finite:
            return -1, it + 1
        _lu_solve(F, ipiv, dy)
        if corr != 1.0:
            for i in range(n):
                dy[i] *= corr
        dy_norm = _max_norm(dy, scale)
        if not dy_norm < np.inf:
            return -1, it + 1
        if dy_norm_old >= 0.0:
            rate = dy_norm / dy_norm_old
        if rate >= 0.0 and (rate >= 1.0 or rate ** (_NEWTON_MAXITER - it) / (1.0 - rate)
                            * dy_norm > newton_tol):
            return 0, it + 1
        for i in range(n):
            y[i] += dy[i]
            d[i] += dy[i]
        if dy_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dy_norm < newton_tol):
            return 1, it + 1
        dy_norm_old = dy_norm
    return 0, _NEWTON_MAXITER


@njit_free(cache=True, error_model="numpy")
def _accept(D, order, d):
    """Update the difference array after a step (``d`` is its newest difference)."""
    n = D.shape[1]
    for i in range(n):
        D[order + 2, i] = d[i] - D[order + 1, i]
        D[order + 1, i] = d[i]
    for k in range(order, -1, -1):
        for i in range(n):
            D[k, i] += D[k + 1, i]


@njit_free(cache=True, error_model="numpy")
def _dense_output(D, order, t_new, h, t, k_out, k_end, X):
    """The step's interpolant at the samples ``t[k_out:k_end]`` up to ``t_new``;
    returns the next sample's index (scipy's BdfDenseOutput)."""
    n = D.shape[1]
    while k_out < k_end and t[k_out] <= t_new:
        s_k = t[k_out]
        for i in range(n):
            X[i, k_out] = D[0, i]
        prod = 1.0
        for k in range(order):
            prod *= (s_k - (t_new - h * k)) / (h * (1 + k))
            for i in range(n):
                X[i, k_out] += D[k + 1, i] * prod
        k_out += 1
    return k_out


@njit_free(cache=True, error_model="numpy")
def _next_order(D, order, err, scale, dy):
    """``(order change, step factor before safety)``: scipy's choice between the
    orders ``order - 1``, ``order`` and ``order + 1``."""
    n = D.shape[1]
    em = ep = np.inf
    if order > 1:
        for i in range(n):
            dy[i] = _ERROR_CONST[order - 1] * D[order, i]
        em = _max_norm(dy, scale)
    if order < _MAX_ORDER:
        for i in range(n):
            dy[i] = _ERROR_CONST[order + 1] * D[order + 2, i]
        ep = _max_norm(dy, scale)
    f_m = em ** (-1.0 / order) if em > 0.0 else np.inf
    f_0 = err ** (-1.0 / (order + 1)) if err > 0.0 else np.inf
    f_p = ep ** (-1.0 / (order + 2)) if ep > 0.0 else np.inf
    best, change = f_0, 0
    if f_m > best:
        best, change = f_m, -1
    if f_p > best:
        best, change = f_p, 1
    return change, best


@njit_free(cache=True, error_model="numpy")
def _attempt(t_cur, b, min_step, ext, t_hi, p, rtol, atol, newton_tol, D, R, tmp, JT, F, ipiv,
             y, y_pred, psi, d, dy, f, f1, yw, scale, w_lo, w_hi, ist, fst, info):
    """Attempts at one step from ``t_cur`` until one is accepted; False if the step
    size fell below ``min_step`` (``ist``/``fst``: the state, :data:`_IS`/:data:`_FS`).

    Each attempt predicts, then iterates Newton with the LU of ``I - h/alpha J``
    (kept while ``h/alpha`` moved by less than :data:`_LU_KEEP`); a failure
    with a stale Jacobian refreshes it and tries again, a failure with a fresh
    one halves the step; an error estimate above 1 shrinks it.
    """
    n = y.shape[0]
    while True:
        h_abs = fst[_FS.h_abs]
        if h_abs < min_step:
            return False
        order = ist[_IS.order]
        t_new = t_cur + h_abs
        if t_new >= b:
            t_new = b
            _rescale(D, order, (t_new - t_cur) / h_abs, R, tmp)
            ist[_IS.n_equal] = 0
        h = t_new - t_cur
        fst[_FS.h_abs], fst[_FS.h], fst[_FS.t_new] = h, h, t_new
        _predict(D, order, rtol, atol, y_pred, psi, scale)
        c = h / _ALPHA[order]
        outcome = 0
        while True:                     # Newton, with fresher Jacobians
            if ist[_IS.refresh] > 0:    # its columns: the fast ones, or all; after a failed
                # attempt at its last iterate (across an actuator kink it has the
                # solution's side), else at the predictor
                xj = y if ist[_IS.at_iterate] else y_pred
                _rhs_into(t_new, xj, ext, t_hi, p, f)
                full = ist[_IS.refresh] == 2 or w_lo == w_hi
                skip_lo, skip_hi = (n, n) if full else (w_lo, w_hi)
                _jac_columns(t_new, xj, ext, t_hi, p, f, JT, yw, f1, skip_lo, skip_hi)
                info[_INFO.nfev] += n - (skip_hi - skip_lo) + 1
                if full:
                    info[_INFO.njev] += 1
                    ist[_IS.jac_age] = 0
                else:
                    info[_INFO.npjev] += 1
                ist[_IS.refresh], ist[_IS.at_iterate] = 0, 0
                ist[_IS.current_jac], ist[_IS.have_lu] = 1, 0
            if not ist[_IS.have_lu] or abs(c / fst[_FS.c_lu] - 1.0) > _LU_KEEP:
                info[_INFO.nlu] += 1
                ist[_IS.have_lu] = _iteration_matrix(JT, c, F, ipiv)
                fst[_FS.c_lu] = c
                if not ist[_IS.have_lu]:      # singular: a smaller step
                    break
            outcome, n_iter = _newton(t_new, ext, t_hi, p, y_pred, psi, c,
                                      2.0 / (1.0 + c / fst[_FS.c_lu]), F, ipiv, scale,
                                      newton_tol, y, d, dy, f)
            info[_INFO.nfev] += n_iter
            ist[_IS.n_iter] = n_iter
            if outcome == 1 or ist[_IS.current_jac]:
                break
            # a fresh Jacobian, then try again: the loop's own columns, and the
            # weights' too once they are _JAC_AGE accepted steps old
            ist[_IS.refresh] = 2 if ist[_IS.jac_age] >= _JAC_AGE else 1
            ist[_IS.at_iterate] = _JAC_AT_ITERATE and outcome == 0  # not at a NaN iterate
        ist[_IS.nonfinite] = outcome == -1
        if outcome != 1:
            info[_INFO.nrej] += 1
            info[_INFO.nfail] += 1
            fst[_FS.h_abs] = h * _NEWTON_CUT
            _rescale(D, order, _NEWTON_CUT, R, tmp)
            ist[_IS.n_equal] = 0
            fst[_FS.grow_max] = _GROW_AFTER_FAIL
            continue
        for i in range(n):
            scale[i] = atol + rtol * abs(y[i])
            dy[i] = _ERROR_CONST[order] * d[i]
        err = _max_norm(dy, scale)
        fst[_FS.err] = err
        if err <= 1.0:
            return True
        info[_INFO.nrej] += 1
        factor = 0.2
        if err < np.inf:
            factor = max(0.2, _SAFETY / (2 * _NEWTON_MAXITER + ist[_IS.n_iter])
                         * err ** (-1.0 / (order + 1)))
        fst[_FS.h_abs] = h * factor
        _rescale(D, order, factor, R, tmp)
        ist[_IS.n_equal] = 0


@njit(cache=True, error_model="numpy")
def _integrate(x0, edges, t_his, ext_seg, t, seg_lo, seg_hi, X, p, rtol, atol, max_step,
               max_steps, info):
    """Integrate the loop over every segment ``[edges[k], edges[k+1]]``; fill ``X``.

    A variable-order (1 to 5), quasi-constant step BDF with the NDF
    modification: scipy.integrate.BDF's algorithm. Differences from scipy's:
    the error is measured in LSODA's weighted *max* norm (so that the one
    velocity among the 61 states is held to ``rtol`` as LSODA holds it), the
    LU of ``I - h/alpha J`` is kept while ``h/alpha`` changes by less than
    :data:`_LU_KEEP` (as LSODA does), and the Jacobian (forward differences of
    the right-hand side) is refreshed only when Newton fails -- first the
    columns of the loop's own states, the NN weights' too once they are
    :data:`_JAC_AGE` steps old -- and carried across segment edges; each
    segment restarts at order 1 (:func:`_attempt` makes one step).

    Segment ``k`` reads its piecewise signals up to ``t_his[k]`` and its
    Python-evaluated signals from ``ext_seg[k]`` (constant over it); it owns
    the output samples ``seg_lo[k]:seg_hi[k]`` of ``t``. The run guard is
    :class:`~pwlcomp.simulation.guard.RunGuard`'s, compiled: a state reaching
    :data:`~pwlcomp.simulation.guard.DIVERGENCE_LIMIT` stops it, and so does step
    ``max_steps + 1``. ``info`` gets the outcome (by :data:`_INFO`).
    """
    n = x0.shape[0]
    D = np.zeros((_MAX_ORDER + 3, n))
    R = np.empty((3, _MAX_ORDER + 1, _MAX_ORDER + 1))  # _rescale's room
    tmp = np.empty((_MAX_ORDER + 1, n))
    JT, F = np.empty((n, n)), np.empty((n, n))
    ipiv = np.zeros(n, np.int32)
    x = x0.copy()
    f, f1, y, y_pred = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    psi, d, dy, scale, yw = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ist = np.zeros(_N_IS, np.int64)
    fst = np.zeros(_N_FS)
    ist[_IS.refresh] = 2                # 0: keep J, 1: the fast columns, 2: all
    fst[_FS.c_lu] = 1.0
    newton_tol = max(10.0 * _EPS / rtol, min(0.03, math.sqrt(rtol)))
    w_lo, w_hi = _weight_columns(p)
    steps = 0
    t_prev = t_cur = edges[0]
    status = _OK
    n_out = 0
    for seg in range(edges.shape[0] - 1):
        a, b = edges[seg], edges[seg + 1]
        ext = ext_seg[seg]
        k_out = seg_lo[seg]
        while k_out < seg_hi[seg] and t[k_out] <= a:
            for i in range(n):
                X[i, k_out] = x[i]
            k_out += 1
        n_out = max(n_out, k_out)          # a segment with no samples of its own keeps it
        t_cur = a
        if b <= a:
            continue
        # restart at order 1
        h_abs = _initial_step(a, b, x, ext, t_his[seg], p, rtol, atol, max_step, f, f1, y,
                              scale)
        info[_INFO.nfev] += 2
        for i in range(n):
            D[0, i] = x[i]
            D[1, i] = f[i] * h_abs
        ist[_IS.order], ist[_IS.n_equal], ist[_IS.current_jac], ist[_IS.have_lu] = 1, 0, 0, 0
        fst[_FS.h_abs], fst[_FS.grow_max] = h_abs, 10.0
        while t_cur < b:
            min_step = 10.0 * (np.nextafter(t_cur, np.inf) - t_cur)
            h_abs = fst[_FS.h_abs]
            if h_abs > max_step or h_abs < min_step:
                h_new = max_step if h_abs > max_step else min_step
                _rescale(D, ist[_IS.order], h_new / h_abs, R, tmp)
                fst[_FS.h_abs] = h_new
                ist[_IS.n_equal] = 0
            if not _attempt(t_cur, b, min_step, ext, t_his[seg], p, rtol, atol, newton_tol, D,
                            R, tmp, JT, F, ipiv, y, y_pred, psi, d, dy, f, f1, yw, scale,
                            w_lo, w_hi, ist, fst, info):
                status = _NONFINITE if ist[_IS.nonfinite] else _FAILED
                break
            t_new, order = fst[_FS.t_new], ist[_IS.order]
            steps += 1                          # the guard sees every accepted step
            if steps > max_steps:
                info[_INFO.t_stop] = t_prev + 0.5 * (t_new - t_prev)
                status = _BUDGET
                break
            t_prev = t_new
            _accept(D, order, d)
            k_out = _dense_output(D, order, t_new, fst[_FS.h], t, k_out, seg_hi[seg], X)
            n_out = max(n_out, k_out)          # a segment with no samples of its own keeps it
            t_cur = t_new
            ist[_IS.current_jac] = 0
            ist[_IS.jac_age] += 1
            if not _max_abs(y) < DIVERGENCE_LIMIT:
                status = _DIVERGED
                break
            ist[_IS.n_equal] += 1
            if ist[_IS.n_equal] < order + 1:
                continue
            change, best = _next_order(D, order, fst[_FS.err], scale, dy)
            factor = min(fst[_FS.grow_max],
                         _SAFETY / (2 * _NEWTON_MAXITER + ist[_IS.n_iter]) * best)
            ist[_IS.order] = order + change
            fst[_FS.grow_max] = 10.0
            fst[_FS.h_abs] *= factor
            _rescale(D, order + change, factor, R, tmp)
            ist[_IS.n_equal] = 0
        if status != _OK:
            break
        for i in range(n):
            x[i] = D[0, i]                      # the state at b
    info[_INFO.status] = status
    info[_INFO.t] = t_cur
    info[_INFO.n_out] = n_out
    info[_INFO.steps] = steps
    info[_INFO.t_prev] = t_prev
    return status
