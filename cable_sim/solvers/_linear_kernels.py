"""Compiled triangular solves with LAPACK's LU factors, dense (``getrf``) or banded
(``gbtrf``), for the Newton loops (``linear.Factorization`` holds the factors; its Python
``solve`` calls LAPACK's own ``getrs`` / ``gbtrs``, the reference these equal in tests).

Both take Fortran-order factors, so the inner loops run down columns (contiguous).
"""

import numpy as np

from cable_sim.mechanics.jit import njit


@njit
def lu_solve(lu, piv, b):
    """Solve with ``scipy.linalg.lu_factor`` factors (getrf row interchanges, 0-based), in
    place; ``lu`` (n, n) Fortran order."""
    n = b.shape[0]
    for i in range(n):
        p = piv[i]
        if p != i:
            b[i], b[p] = b[p], b[i]
    for k in range(n):                      # L y = P b, unit diagonal, by columns
        bk = b[k]
        for i in range(k + 1, n):
            b[i] -= lu[i, k] * bk
    for k in range(n - 1, -1, -1):          # U x = y, by columns
        bk = b[k] / lu[k, k]
        b[k] = bk
        for i in range(k):
            b[i] -= lu[i, k] * bk
    return b


@njit
def band_solve(ab, piv, kl, ku, b):
    """Solve with ``dgbtrf`` factors, in place (the algorithm of ``dgbtrs``, no transpose).

    ``ab`` (2 kl + ku + 1, n) Fortran order: L's multipliers in rows ``kl + ku + 1 ..``
    below the diagonal row ``kl + ku``, U (``kl + ku`` superdiagonals) in rows ``0 .. kl +
    ku``; ``piv`` (n,) 0-based row interchanges of the forward elimination.  The inner
    loops run on slices of a column (no index arithmetic on negative-capable ints: about
    2x faster than 2-D indexing at n = 1211, kl = ku = 11).
    """
    n = b.shape[0]
    kd = kl + ku
    ld = ab.shape[0]
    f = ab.T.ravel()                        # column j at f[j ld : (j + 1) ld], a view
    for j in range(n - 1):                  # L: interchange, then eliminate below
        p = piv[j]
        if p != j:
            t = b[j]
            b[j] = b[p]
            b[p] = t
        bj = b[j]
        k = min(kl, n - 1 - j)
        bb = b[j + 1: j + 1 + k]
        col = f[j * ld + kd + 1: j * ld + kd + 1 + k]
        for i in range(k):
            bb[i] -= col[i] * bj
    for j in range(n - 1, -1, -1):          # U x = y, by columns (dtbsv)
        bj = b[j] / f[j * ld + kd]
        b[j] = bj
        k = min(kd, j)
        bb = b[j - k: j]
        col = f[j * ld + kd - k: j * ld + kd]
        for i in range(k):
            bb[i] -= col[i] * bj
    return b


@njit
def factor_solve(lu, piv, pos, kl, ku, b):
    """Solve in place with dense factors (``kl < 0``) or band factors of the unknowns
    reordered by ``pos`` (unknown ``i`` at band position ``pos[i]``)."""
    if kl < 0:
        return lu_solve(lu, piv, b)
    n = b.shape[0]
    y = np.empty(n)
    for i in range(n):
        y[pos[i]] = b[i]
    band_solve(lu, piv, kl, ku, y)
    for i in range(n):
        b[i] = y[pos[i]]
    return b
