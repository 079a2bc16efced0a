"""Compiled kernels for ANCF3333 forces and Jacobians (the numpy path is the reference).

They evaluate exactly the formulas of ``ancf3333.ANCF3333.forces`` / ``jacobians`` from the
same precomputed tensor ``C`` (ne, 9, 9, 9, 9), fused into one pass over elements so that a
small mesh costs microseconds instead of the numpy call overhead.  Two foldings over the
symmetric index pairs cut the work:

* force: ``S_hat = C : A`` with ``S_hat`` and ``A`` symmetric becomes a 45 x 45 product over
  the (i <= j) pairs (``symmetric_tensor``), 2025 multiply-adds instead of 6561;
* Jacobian: ``T[a, I, J, L] = sum_K X[K, a] C[K, I, J, L]`` is symmetric in (J, L), so only
  its 45 pairs are formed from ``Ps[K, I, p] = C[K, I, J_p, L_p]`` (``jacobian_tensor``),
  10935 multiply-adds instead of 19683.

Tests check them against the numpy path to 1e-12.
"""

import numpy as np

from cable_sim.mechanics.jit import njit

NV = 9
#: Upper-triangle index pairs (i <= j) of a symmetric 9x9 matrix: 45 of them.
PAIRS_I, PAIRS_J = np.triu_indices(NV)
NP = len(PAIRS_I)
#: PAIR_INDEX[i, j] = pair number of (min(i, j), max(i, j)).
PAIR_INDEX = np.zeros((NV, NV), np.int64)
PAIR_INDEX[PAIRS_I, PAIRS_J] = np.arange(NP)
PAIR_INDEX[PAIRS_J, PAIRS_I] = np.arange(NP)


def symmetric_tensor(C):
    """Fold ``C`` (ne, 9, 9, 9, 9) to (ne, 45, 45) over the symmetric pairs of S_hat and A.

    ``S_hat[i, j] = sum_kl C[i, j, k, l] A[k, l]`` with A symmetric becomes a 45 x 45 product
    (off-diagonal A pairs counted twice).
    """
    Cr = C[:, PAIRS_I, PAIRS_J]                  # (ne, 45, 9, 9)
    Cs = Cr[:, :, PAIRS_I, PAIRS_J].copy()       # (ne, 45, 45)
    Cs[:, :, PAIRS_I != PAIRS_J] *= 2.0
    return np.ascontiguousarray(Cs)


def jacobian_tensor(C):
    """``Ps[e, K, I, p] = C[e, K, I, J_p, L_p]``, shape (ne, 9, 9, 45) (C symmetric in J, L)."""
    return np.ascontiguousarray(C[:, :, :, PAIRS_I, PAIRS_J])


@njit
def _gather(q, dofs, X, shift):
    """Element nodal vectors X (9, 3) from the global vector and the element's 27 dofs;
    with ``shift`` the start node's position is subtracted from the three positions (rows
    0, 3, 6), as ``ancf3333._shifted`` does (exact: C annihilates translations)."""
    for i in range(NV):
        for a in range(3):
            X[i, a] = q[dofs[3 * i + a]]
    if shift:
        for a in range(3):
            c = X[0, a]
            X[0, a] = 0.0
            X[3, a] -= c
            X[6, a] -= c


@njit
def _resultant(Cs, S0, X, V, tau, out):
    """``S_hat`` (elastic + damping) of one element into ``out`` (9, 9) from the folded C."""
    A = np.empty(NP)
    p = 0
    for i in range(NV):
        for j in range(i, NV):
            s = 0.0
            for a in range(3):
                s += X[i, a] * X[j, a]
            if tau != 0.0:
                d = 0.0
                for a in range(3):
                    d += V[i, a] * X[j, a] + X[i, a] * V[j, a]
                s += tau * d
            A[p] = s
            p += 1
    p = 0
    for i in range(NV):
        for j in range(i, NV):
            s = 0.0
            for r in range(NP):
                s += Cs[p, r] * A[r]
            out[i, j] = s - S0[i, j]
            out[j, i] = s - S0[j, i]
            p += 1


@njit
def global_forces(q, v, Cs, S0, tau, dofs):
    """Internal force of the whole mesh, shape (n,).

    q, v (n,); Cs (ne, 45, 45); S0 (ne, 9, 9); tau (s, 0 ignores v); dofs (ne, 27).
    """
    ne = Cs.shape[0]
    f = np.zeros(q.shape[0])
    S = np.empty((NV, NV))
    X = np.empty((NV, 3))
    V = np.zeros((NV, 3))   # velocities; not read when tau = 0
    for e in range(ne):
        _gather(q, dofs[e], X, True)
        if tau != 0.0:
            _gather(v, dofs[e], V, False)
        _resultant(Cs[e], S0[e], X, V, tau, S)
        for i in range(NV):
            for a in range(3):
                s = 0.0
                for k in range(NV):
                    s += S[i, k] * X[k, a]
                f[dofs[e, 3 * i + a]] += 2.0 * s
    return f


@njit
def global_jacobians(q, v, Cs, Ps, S0, tau, dofs):
    """Internal force (n,), d f / d q per element (ne, 27, 27), d f / d v per element.

    Ps (ne, 9, 9, 45) from ``jacobian_tensor``; the rest as in ``global_forces``.  The
    damping Jacobian is all zeros when tau = 0.
    """
    ne = Cs.shape[0]
    f = np.zeros(q.shape[0])
    K = np.zeros((ne, 27, 27))
    Cd = np.zeros((ne, 27, 27))
    S = np.empty((NV, NV))
    X = np.empty((NV, 3))
    V = np.zeros((NV, 3))   # velocities; not read when tau = 0
    Tp = np.empty(NP)
    T = np.empty((3, NV, NV, NV))
    pidx = PAIR_INDEX
    for e in range(ne):
        _gather(q, dofs[e], X, True)
        if tau != 0.0:
            _gather(v, dofs[e], V, False)
        _resultant(Cs[e], S0[e], X, V, tau, S)
        for i in range(NV):
            for a in range(3):
                s = 0.0
                for k in range(NV):
                    s += S[i, k] * X[k, a]
                f[dofs[e, 3 * i + a]] += 2.0 * s
        # T[a, I, p] = sum_K X[K, a] Ps[K, I, p] over the 45 (J <= L) pairs, then unfolded
        # to T[a, I, J, L] so that the contraction below runs over contiguous memory.
        Pe = Ps[e]
        for a in range(3):
            for i in range(NV):
                for p in range(NP):
                    s = 0.0
                    for k in range(NV):
                        s += X[k, a] * Pe[k, i, p]
                    Tp[p] = s
                for j in range(NV):
                    for l in range(NV):
                        T[a, i, j, l] = Tp[pidx[j, l]]
        for i in range(NV):
            for a in range(3):
                row = 3 * i + a
                for j in range(NV):
                    for b in range(3):
                        km = 0.0
                        for l in range(NV):
                            km += T[a, i, j, l] * X[l, b]
                        col = 3 * j + b
                        K[e, row, col] = 4.0 * km
                        if tau != 0.0:
                            kv = 0.0
                            for l in range(NV):
                                kv += T[a, i, j, l] * V[l, b]
                            K[e, row, col] += 4.0 * tau * kv
                            Cd[e, row, col] = 4.0 * tau * km
                        if a == b:
                            K[e, row, col] += 2.0 * S[i, j]
    return f, K, Cd


def kernel_arrays(Cs, S0, dofs):
    """The flat arrays of ``kernel_force``: ``Cs`` and ``S0`` raveled; ``[ne, dofs...]``."""
    return (np.ascontiguousarray(np.concatenate([Cs.ravel(), S0.ravel()])),
            np.concatenate([[len(dofs)], np.ravel(dofs)]).astype(np.int64))


@njit
def kernel_force(q, v, tau, floats, ints):
    """``global_forces`` from the flat arrays of ``kernel_arrays`` (``base.ForceKernel``)."""
    ne = ints[0]
    Cs = floats[: ne * NP * NP].reshape(ne, NP, NP)
    S0 = floats[ne * NP * NP:].reshape(ne, NV, NV)
    return global_forces(q, v, Cs, S0, tau, ints[1:].copy().reshape(ne, 27))
