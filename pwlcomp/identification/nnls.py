"""Non-negative least squares for the slopes, on the normal equations of small problems.

:func:`nnls_batch` solves many problems of a few unknowns at once (an active-set iteration
vectorised over the problems), and :func:`nnls_gram` one at a time (Lawson and Hanson's
algorithm), for the rows the batch leaves unsettled. Both take the Gram matrix ``AᵀA``
and ``Aᵀy`` instead of ``A`` (the breakpoint search builds them from prefix sums).
"""

from __future__ import annotations

import numpy as np

__all__ = ["nnls_batch", "nnls_gram"]


def nnls_gram(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Lawson and Hanson's non-negative least squares on the normal equations.

    Parameters
    ----------
    G : numpy.ndarray
        ``AᵀA``, shape ``(K, K)``, positive definite.
    h : numpy.ndarray
        ``Aᵀy``, shape ``(K,)``.

    Returns
    -------
    numpy.ndarray
        The ``x >= 0`` that minimises ``|A x - y|²``.

    Examples
    --------
    >>> G, h = np.eye(2), np.array([1.0, -2.0])      # A = I, y = (1, -2): clip at 0
    >>> nnls_gram(G, h).tolist()
    [1.0, 0.0]
    """
    K = len(h)
    x, passive = np.zeros(K), np.zeros(K, bool)
    tol = 1e-12 * max(1.0, float(np.max(np.abs(h))))
    for _ in range(3 * K):
        w = h - G @ x
        if passive.all() or np.max(np.where(passive, -np.inf, w)) <= tol:
            break
        passive[int(np.argmax(np.where(passive, -np.inf, w)))] = True
        for _ in range(3 * K):
            z = np.zeros(K)
            z[passive] = np.linalg.solve(G[np.ix_(passive, passive)], h[passive])
            if np.all(z[passive] > 0):
                x = z
                break
            neg = passive & (z <= 0)
            step = np.min(x[neg] / (x[neg] - z[neg]))
            x = x + step * (z - x)
            passive &= x > tol
    return x


def nnls_batch(G: np.ndarray, h: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Non-negative least squares for many small problems at once, from their
    unconstrained solutions ``X``.

    An active-set iteration on all rows together: slopes that come out negative are
    fixed at 0 and the rest solved again; a fixed slope whose release would lower the
    RSS (the KKT condition it breaks) is released, the one with the steepest gradient
    first. A row that has not settled after ``4 K`` rounds is solved by
    :func:`nnls_gram`. The KKT conditions are sufficient for this convex problem, so
    every row returned is exact.

    Parameters
    ----------
    G : numpy.ndarray
        ``AᵀA`` of every problem, shape ``(J, K, K)``.
    h : numpy.ndarray
        ``Aᵀy``, shape ``(J, K)``.
    X : numpy.ndarray
        The unconstrained solutions, shape ``(J, K)``.

    Returns
    -------
    numpy.ndarray
        The non-negative solutions, shape ``(J, K)``.

    Examples
    --------
    >>> G = np.array([[[2.0, 1.0], [1.0, 2.0]]]); h = np.array([[3.0, -3.0]])
    >>> X = np.linalg.solve(G, h[..., None])[..., 0]   # (3, -3): the second is negative
    >>> nnls_batch(G, h, X).tolist()                   # x2 = 0, then 2 x1 = 3
    [[1.5, 0.0]]
    """
    J, K = X.shape
    fixed = X < 0
    eye = np.eye(K, dtype=bool)
    tol = 1e-9 * np.maximum(1.0, np.max(np.abs(h), axis=1, keepdims=True))
    todo = np.ones(J, bool)
    for _ in range(4 * K):
        Gm = np.where(fixed[:, :, None] | fixed[:, None, :], eye, G)
        X = np.where(fixed, 0.0, np.linalg.solve(Gm, np.where(fixed, 0.0, h)[:, :, None])[..., 0])
        neg = (X < 0) & ~fixed
        fixed |= neg
        grad = np.where(fixed, h - np.einsum("jik,jk->ji", G, X), -np.inf)
        release = (grad > tol) & ~np.any(neg, axis=1, keepdims=True)
        todo = np.any(neg, axis=1) | np.any(release, axis=1)
        if not todo.any():
            return X
        rows = np.flatnonzero(np.any(release, axis=1))
        fixed[rows, np.argmax(grad[rows], axis=1)] = False
    for r in np.flatnonzero(todo):
        X[r] = nnls_gram(G[r], h[r])
    return X
