"""Compiled kernels for ANCF3243 forces and Jacobians (the numpy path is the reference).

They evaluate exactly the formulas of ``ancf3243.ANCF3243.forces`` / ``jacobians`` from the
same precomputed tensor ``C``, fused into one pass over elements so that a small mesh costs
microseconds rather than the tens of microseconds of numpy call overhead
(benchmarks/bench_swing.py measures both).  Tests check them against the numpy path.
"""

import numpy as np

from cable_sim.mechanics.jit import njit

#: Upper-triangle index pairs (i <= j) of a symmetric 8x8 matrix: 36 of them.
PAIRS_I, PAIRS_J = np.triu_indices(8)


def symmetric_tensor(C):
    """Fold ``C`` (ne, 8, 8, 8, 8) to (ne, 36, 36) over the symmetric pairs of S_hat and A.

    ``S_hat[i, j] = sum_kl C[i, j, k, l] A[k, l]`` with A symmetric becomes a 36 x 36 product
    (off-diagonal A pairs counted twice), a third of the 64 x 64 work.
    """
    Cr = C[:, PAIRS_I, PAIRS_J]                  # (ne, 36, 8, 8)
    Cs = Cr[:, :, PAIRS_I, PAIRS_J].copy()       # (ne, 36, 36)
    Cs[:, :, PAIRS_I != PAIRS_J] *= 2.0
    return np.ascontiguousarray(Cs)


@njit
def _element(q, base):
    X = np.empty((8, 3))
    for i in range(8):
        for a in range(3):
            X[i, a] = q[base + 3 * i + a]
    return X


@njit
def _resultant(Cs, X, V, tau, out):
    """S_hat (+ damping) of one element into ``out`` (8, 8) from the folded tensor."""
    A = np.empty(36)
    p = 0
    for i in range(8):
        for j in range(i, 8):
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
    for i in range(8):
        for j in range(i, 8):
            s = 0.0
            for r in range(36):
                s += Cs[p, r] * A[r]
            out[i, j] = s
            out[j, i] = s
            p += 1


@njit
def global_forces(q, v, Cs, S0, tau, first):
    """Internal force of the whole cable, shape (12 * n_nodes,)."""
    ne = Cs.shape[0]
    f = np.zeros(q.shape[0])
    S = np.empty((8, 8))
    for e in range(ne):
        base = 12 * first[e]     # element e joins nodes first[e] and first[e] + 1
        X = _element(q, base)
        V = _element(v, base) if tau != 0.0 else X
        _resultant(Cs[e], X, V, tau, S)
        for i in range(8):
            for a in range(3):
                s = 0.0
                for k in range(8):
                    s += (S[i, k] - S0[e, i, k]) * X[k, a]
                f[base + 3 * i + a] += 2.0 * s
    return f


@njit
def global_jacobians(q, v, Cs, P, S0, tau, first):
    """Internal force (n,), d f / d q per element (ne, 24, 24), d f / d v per element."""
    ne = Cs.shape[0]
    f = np.zeros(q.shape[0])
    K = np.zeros((ne, 24, 24))
    Cd = np.zeros((ne, 24, 24))
    S = np.empty((8, 8))
    T = np.empty((3, 8, 8, 8))
    for e in range(ne):
        base = 12 * first[e]     # element e joins nodes first[e] and first[e] + 1
        X = _element(q, base)
        V = _element(v, base) if tau != 0.0 else X
        _resultant(Cs[e], X, V, tau, S)
        for i in range(8):
            for k in range(8):
                S[i, k] -= S0[e, i, k]
        for i in range(8):
            for a in range(3):
                s = 0.0
                for k in range(8):
                    s += S[i, k] * X[k, a]
                f[base + 3 * i + a] += 2.0 * s
        # T[a, I, J, L] = sum_K X[K, a] P[K, I, J, L]
        Pe = P[e]
        for a in range(3):
            for r in range(512):
                s = 0.0
                for k in range(8):
                    s += X[k, a] * Pe[k, r]
                T[a, r // 64, (r // 8) % 8, r % 8] = s
        for i in range(8):
            for a in range(3):
                for j in range(8):
                    for b in range(3):
                        km = 0.0
                        kv = 0.0
                        for l in range(8):
                            km += T[a, i, j, l] * X[l, b]
                            kv += T[a, i, j, l] * V[l, b]
                        row, col = 3 * i + a, 3 * j + b
                        K[e, row, col] = 4.0 * km
                        if tau != 0.0:
                            K[e, row, col] += 4.0 * tau * kv
                            Cd[e, row, col] = 4.0 * tau * km
                        if a == b:
                            K[e, row, col] += 2.0 * S[i, j]
    return f, K, Cd


def kernel_arrays(Cs, S0, first):
    """The flat arrays of ``kernel_force``: ``Cs`` and ``S0`` raveled; ``[ne, first...]``."""
    return (np.ascontiguousarray(np.concatenate([Cs.ravel(), S0.ravel()])),
            np.concatenate([[len(first)], first]).astype(np.int64))


@njit
def kernel_force(q, v, tau, floats, ints):
    """``global_forces`` from the flat arrays of ``kernel_arrays`` (``base.ForceKernel``)."""
    ne = ints[0]
    Cs = floats[: ne * 1296].reshape(ne, 36, 36)
    S0 = floats[ne * 1296:].reshape(ne, 8, 8)
    return global_forces(q, v, Cs, S0, tau, ints[1:])
