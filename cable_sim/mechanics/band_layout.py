"""Band layout of the iteration matrix: an ordering of ``[q; lam]`` that keeps it narrow,
and where each of its entries sits in LAPACK's band storage.

The cable's mass and stiffness couple a node only with its neighbours, so in node order the
coordinate block is banded (half bandwidth ``Cable.band``).  The constraint rows of
``[[A, B^T], [B, 0]]`` touch a few nodes each (a chain's ends, ties); placed in the order
just before (or after) the coordinates they touch, they widen the band only locally, and
the whole matrix keeps a half bandwidth near the cable's.  Candidates: every constraint's
multipliers before its first column or after its last (greedy choice, constraint by
constraint), reverse Cuthill-McKee of the whole pattern, and the given order; the
narrowest wins.  A
constraint between far-apart nodes (a tie between two chains) may still leave a wide band;
``Model`` then keeps dense or sparse algebra.

Storage (``dgbtrf``): ``ab`` of shape ``(2 kl + ku + 1, N)``, Fortran order, entry
``A[i, j]`` at ``ab[kl + ku + p_i - p_j, p_j]`` with ``p = pos`` the band order; rows
``0 .. kl - 1`` are the factorization's fill-in.  It is held as the C-order transpose
``(N, ldab)``, so that assembly adds into flat indices ``p_j ldab + kl + ku + p_i - p_j``.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee


class BandLayout:
    """A band order of ``N`` unknowns and its storage indices.

    Parameters
    ----------
    pos : ndarray of int, shape (N,)
        Position of unknown ``i`` (coordinates first, then multipliers) in the band order.
    half : int
        Half bandwidth in that order (``kl = ku = half``: the pattern is symmetric).
    """

    def __init__(self, pos, half):
        self.pos = np.ascontiguousarray(pos, np.int64)
        self.N = len(self.pos)
        self.kl = self.ku = int(half)
        #: leading dimension of the band storage
        self.ldab = 2 * self.kl + self.ku + 1

    def flat(self, rows, cols):
        """Flat indices of entries ``(rows, cols)`` (original numbering) in the C-order
        ``(N, ldab)`` transpose of the band storage."""
        pi, pj = self.pos[rows], self.pos[cols]
        d = pi - pj
        if d.size and np.max(np.abs(d)) > self.kl:
            raise ValueError("entry outside the band")
        return pj * self.ldab + self.kl + self.ku + d

    def assemble(self, flat, values, base=None):
        """Band storage ``(ldab, N)`` (Fortran order) of the summed entries, plus ``base``
        (a ``(N, ldab)`` array, e.g. a constant part) when given."""
        out = np.bincount(flat, weights=values, minlength=self.N * self.ldab)
        out = out.reshape(self.N, self.ldab)
        if base is not None:
            out += base
        return out.T

    def to_dense(self, ab):
        """The dense ``(N, N)`` matrix of band storage ``ab`` (original numbering; tests)."""
        N, k = self.N, self.kl + self.ku
        A = np.zeros((N, N))
        pj = np.arange(N)
        for d in range(-self.ku, self.kl + 1):
            pi = pj + d
            ok = (pi >= 0) & (pi < N)
            A[pi[ok], pj[ok]] = ab[k + d, pj[ok]]
        inv = np.argsort(self.pos)          # original index of each band position
        out = np.empty_like(A)
        out[np.ix_(inv, inv)] = A
        return out


class BandMatrix:
    """An iteration matrix in band storage: ``layout`` and ``ab`` (ldab, N), Fortran order."""

    def __init__(self, layout, ab):
        self.layout, self.ab = layout, ab
        self.shape = (layout.N, layout.N)

    def toarray(self):
        """Dense ``(N, N)``, original numbering (tests and small checks only)."""
        return self.layout.to_dense(self.ab)


def half_bandwidth(pos, rows, cols):
    """Largest ``|pos[i] - pos[j]|`` over the pattern's entries."""
    if len(rows) == 0:
        return 0
    return int(np.max(np.abs(pos[rows] - pos[cols])))


def kkt_layout(n, rows, cols, constraint_cols):
    """The narrowest band layout found for a KKT matrix.

    Parameters
    ----------
    n : int
        Number of coordinates (unknowns ``0 .. n - 1``; multipliers follow).
    rows, cols : ndarray of int
        Coordinate-coordinate pattern (symmetric; duplicates allowed).
    constraint_cols : list of (int, ndarray)
        Per constraint, its number of rows and the coordinates it touches, in row order.

    Returns
    -------
    BandLayout
    """
    m = sum(k for k, _ in constraint_cols)
    N = n + m
    cr, cc = [np.asarray(rows, np.int64)], [np.asarray(cols, np.int64)]
    r0 = n
    spans = []
    for k, c in constraint_cols:
        c = np.asarray(c, np.int64)
        lam = np.arange(r0, r0 + k)
        cr += [np.repeat(lam, len(c)), np.tile(c, k)]
        cc += [np.tile(c, k), np.repeat(lam, len(c))]
        spans.append((r0, k, int(c.min()) if len(c) else 0, int(c.max()) if len(c) else 0))
        r0 += k
    R, C = np.concatenate(cr), np.concatenate(cc)
    best = _interleaved(n, N, spans, R, C)
    A = sp.csr_matrix((np.ones(len(R)), (R, C)), shape=(N, N))
    rcm = np.empty(N, np.int64)
    rcm[reverse_cuthill_mckee(A, symmetric_mode=True)] = np.arange(N)
    for pos in (rcm, np.arange(N)):         # RCM, and never worse than no reordering
        h = half_bandwidth(pos, R, C)
        if h < best[1]:
            best = (pos, h)
    return BandLayout(*best)


def _interleaved(n, N, spans, R, C):
    """Coordinates in their order, each constraint's multipliers just before its first
    column or just after its last, chosen greedily (two passes); ``(pos, half)``."""
    after = [False] * len(spans)

    def order():
        key = np.concatenate([np.arange(n, dtype=float), np.empty(N - n)])
        for (r0, k, lo, hi), a in zip(spans, after):
            key[r0: r0 + k] = hi + 0.5 if a else lo - 0.5
        # stable: a constraint's rows keep their order, coordinates precede equal keys
        perm = np.lexsort((np.arange(N), key))
        pos = np.empty(N, np.int64)
        pos[perm] = np.arange(N)
        return pos

    pos = order()
    h = half_bandwidth(pos, R, C)
    for _ in range(2):
        for i in range(len(spans)):
            after[i] = not after[i]
            p2 = order()
            h2 = half_bandwidth(p2, R, C)
            if h2 < h:
                pos, h = p2, h2
            else:
                after[i] = not after[i]
    return pos, h
