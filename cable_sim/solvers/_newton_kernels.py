"""Compiled Newton updates of the generalized-alpha stepper (dense or banded factors).

One call does what the numpy path of ``GeneralizedAlpha._attempt`` does in a dozen small
numpy calls (residual, LU solve with LAPACK's factors, corrections): on the paper's small
meshes numpy's per-call overhead, not arithmetic, set the step time.  The numpy path stays
the reference; tests check both give the same trajectory.
"""

import numpy as np

from cable_sim.mechanics.elements._kernels import element_force
from cable_sim.mechanics.jit import njit
from cable_sim.solvers._linear_kernels import factor_solve, lu_solve


@njit
def newton_update(M, J, lam, Q, phi, qdd, q, v, abar, lu, piv, ck, bp, cv, ca):
    """One Newton correction; updates q, v, abar, qdd, lam in place.

    Returns the largest coordinate correction, or -1.0 if the correction is not finite.
    """
    n = q.shape[0]
    m = phi.shape[0]
    b = np.empty(n + m)
    for i in range(n):
        s = -Q[i]
        for k in range(n):
            s += M[i, k] * qdd[k]
        for k in range(m):
            s += J[k, i] * lam[k]
        b[i] = -ck * s
    for k in range(m):
        b[n + k] = -phi[k]
    lu_solve(lu, piv, b)
    return apply_correction(b, q, qdd, v, abar, lam, bp, cv, ca)


@njit
def apply_correction(b, q, qdd, v, abar, lam, bp, cv, ca):
    """Add the Newton correction ``b = [dq; dmu]`` to the step's unknowns, in place.

    Returns the largest coordinate correction, or -1.0 if the correction is not finite.
    """
    n, m = q.shape[0], lam.shape[0]
    for i in range(n + m):
        if not np.isfinite(b[i]):
            return -1.0
    err = 0.0
    for i in range(n):
        d = b[i]
        q[i] += d
        qdd[i] += bp * d
        v[i] += cv * d
        abar[i] += ca * d
        if abs(d) > err:
            err = abs(d)
    for k in range(m):
        lam[k] += bp * b[n + k]
    return err


@njit
def constraint_residual(B, bptr, bcols, g, q, out, at):
    """``-(B q - g)`` (the Newton right-hand side's constraint part) into ``out[at:]``,
    summed over each row's columns only (CSR pattern ``bptr``, ``bcols``); returns max |phi|."""
    phimax = 0.0
    for k in range(g.shape[0]):
        s = -g[k]
        for p in range(bptr[k], bptr[k + 1]):
            j = bcols[p]
            s += B[k, j] * q[j]
        out[at + k] = -s
        if abs(s) > phimax:
            phimax = abs(s)
    return phimax


@njit
def band_product(Mb, x, out):
    """``out += M x`` with ``M = S (x) I3`` given by S's band by columns (``Model.M_band``:
    ``S[a, c] = Mb[c, b + a - c]``), column by column: each ``out[i]`` sums its nonzero
    terms in increasing column order, as a row-wise product over the full band would (the
    same bits), with a third of its multiplications."""
    ns = Mb.shape[0]
    bs = (Mb.shape[1] - 1) // 2
    for c in range(ns):
        x0, x1, x2 = x[3 * c], x[3 * c + 1], x[3 * c + 2]
        for a in range(max(0, c - bs), min(ns, c + bs + 1)):
            s = Mb[c, bs + a - c]
            out[3 * a] += s * x0
            out[3 * a + 1] += s * x1
            out[3 * a + 2] += s * x2


@njit
def cable_newton(q, v, qdd, abar, lam, Mb, loads, B, bptr, bcols, g, kind, floats, ints, tau,
                 lu, piv, pos, kl, ku, ck, bp, cv, ca, tol, phi_tol, max_iter, refreshed, it0,
                 prev, refresh_theta):
    """Modified-Newton iterations of one generalized-alpha step of a cable model whose
    constraints are linear in q (``phi = B q - g``), with the element's compiled force
    kernel (``base.ForceKernel``: ``kind``, ``floats``, ``ints``).

    Same iteration and acceptance logic as ``GeneralizedAlpha._attempt`` (the reference).
    ``Mb`` is the mass matrix as its scalar band (``Model.M_band``, ``band_product``);
    ``B`` (m, n) is read on each row's columns ``bcols[bptr[k]:bptr[k + 1]]``
    only; ``(lu, piv, pos, kl, ku)`` are dense or band factors (``factor_solve``).  Work per
    iteration is O(n b + n kl + nnz(B)).
    Returns ``(code, iterations, last correction, max |phi|)``; code 0 converged, 1 wants a
    fresh factorization, 2 diverged, 3 non-finite, 4 iteration limit.
    """
    n = q.shape[0]
    m = g.shape[0]
    b = np.empty(n + m)
    it = it0
    err = 0.0
    while it < max_iter:
        fint = element_force(kind, q, v, tau, floats, ints)
        phimax = constraint_residual(B, bptr, bcols, g, q, b, n)
        for i in range(n):
            b[i] = fint[i] - loads[i]
        band_product(Mb, qdd, b)
        for k in range(m):                   # + B^T lam, on B's nonzero columns
            lk = lam[k]
            for p in range(bptr[k], bptr[k + 1]):
                j = bcols[p]
                b[j] += B[k, j] * lk
        for i in range(n):
            b[i] = -ck * b[i]
        factor_solve(lu, piv, pos, kl, ku, b)
        it += 1
        err = apply_correction(b, q, qdd, v, abar, lam, bp, cv, ca)
        if err < 0.0:
            return 3, it, err, phimax
        theta = err / prev if prev > 0.0 else 0.0
        prev = err
        if theta >= 1.0 or (theta > refresh_theta and not refreshed):
            if refreshed and theta >= 1.0:
                return 2, it, err, phimax
            return 1, it, err, phimax
        safety = 1.0
        if theta > 0.0:
            safety = max(1.0, theta / (1.0 - theta))
        if err * safety <= tol and phimax <= 1e3 * phi_tol:
            phimax = constraint_residual(B, bptr, bcols, g, q, b, n)
            if phimax <= phi_tol:
                return 0, it, err, phimax
        if it >= 5 and not refreshed:
            return 1, it, err, phimax
    return 4, it, err, phimax


@njit
def predict(q0, v0, a0, abar0, h, am, beta, gamma):
    """Generalized-alpha predictor with the true acceleration held (as in ``_attempt``):
    returns new arrays ``q, v, qdd, abar``."""
    n = q0.shape[0]
    q, v, qdd, abar = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    c1, c2 = h * h * (0.5 - beta), h * h * beta
    c3, c4 = h * (1.0 - gamma), h * gamma
    for i in range(n):
        ab = (a0[i] - am * abar0[i]) / (1.0 - am)
        qdd[i] = a0[i]
        abar[i] = ab
        q[i] = q0[i] + h * v0[i] + c1 * abar0[i] + c2 * ab
        v[i] = v0[i] + c3 * abar0[i] + c4 * ab
    return q, v, qdd, abar
