"""Compiled Newton update for the dense path of the generalized-alpha stepper.

One call does what the numpy path of ``GeneralizedAlpha._attempt`` does in a dozen small
numpy calls (residual, LU solve with LAPACK's factors, corrections): on the paper's small
meshes numpy's per-call overhead, not arithmetic, set the step time.  The numpy path stays
the reference; tests check both give the same trajectory.
"""

import numpy as np

from cable_sim.mechanics.elements._kernels import element_force
from cable_sim.mechanics.jit import njit


@njit
def lu_solve(lu, piv, b):
    """Solve with ``scipy.linalg.lu_factor`` factors (getrf row interchanges), in place."""
    n = b.shape[0]
    for i in range(n):
        p = piv[i]
        if p != i:
            b[i], b[p] = b[p], b[i]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= lu[i, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= lu[i, k] * b[k]
        b[i] = s / lu[i, i]
    return b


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
def cable_newton(q, v, qdd, abar, lam, M, loads, B, g, kind, floats, ints, tau, lu, piv, ck, bp,
                 cv, ca, tol, phi_tol, max_iter, refreshed, it0, prev, refresh_theta, band):
    """Modified-Newton iterations of one generalized-alpha step of a cable model whose
    constraints are linear in q (``phi = B q - g``), with the element's compiled force
    kernel (``base.ForceKernel``: ``kind``, ``floats``, ``ints``).

    Same iteration and acceptance logic as ``GeneralizedAlpha._attempt`` (the reference).
    ``band`` is the mass matrix's half bandwidth (``Cable.band``).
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
        phimax = 0.0
        for k in range(m):
            s = -g[k]
            for i in range(n):
                s += B[k, i] * q[i]
            b[n + k] = -s
            if abs(s) > phimax:
                phimax = abs(s)
        for i in range(n):
            s = fint[i] - loads[i]
            # M is banded (a node's coordinates couple with its neighbours' only)
            for k in range(max(0, i - band), min(n, i + band + 1)):
                s += M[i, k] * qdd[k]
            for k in range(m):
                s += B[k, i] * lam[k]
            b[i] = -ck * s
        lu_solve(lu, piv, b)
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
            phimax = 0.0
            for k in range(m):
                s = -g[k]
                for i in range(n):
                    s += B[k, i] * q[i]
                if abs(s) > phimax:
                    phimax = abs(s)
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
