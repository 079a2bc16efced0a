"""The assembled multibody model: coordinates, mass, forces, constraints, iteration matrix.

The integrator and the static solver see only this interface (STYLE: solver protocol):
``n`` coordinates ``q`` with a constant mass matrix, applied-minus-internal forces
``Q(q, v, t)`` with Jacobians, and the stacked constraints ``phi(q, t) = 0`` with
multipliers ``lam`` (paper Eq. 12: ``M q'' + phi_q^T lam = Q``).
"""

import numpy as np
import scipy.sparse as sp

from cable_sim.mechanics.band_layout import BandMatrix, kkt_layout

#: Above this many unknowns (coordinates + multipliers) the iteration matrix is sparse
#: when its band is not narrow.  The crossover was measured by benchmarks/bench_linear.py.
DENSE_LIMIT = 300
#: The band is narrow (and then beats dense and SuperLU at every size, bench_linear.py)
#: when its half bandwidth after reordering is at most this many times the widest block
#: that couples (the cable's own band, a body's coordinates): measured on stars of k
#: chains tied at one node (bench_linear.py), banded leads SuperLU at 3x the cable's band
#: and loses its factorizations 2:1 at 5.2x.
BAND_WIDENING = 4


class Model:
    """Cable (coordinates ``0 .. cable.n``) plus optional extra parts and constraints.

    Parameters
    ----------
    cable : cable_sim.mechanics.cable.Cable
    q0 : ndarray, shape (n,)
        Initial coordinates (the reference shape unless an installed state is solved).
    constraints : list
        Objects with the interface of ``cable_sim.mechanics.constraints.dot``.
    loads : ndarray, shape (n,)
        Constant applied generalized forces (gravity, point forces); scaled by ``load_scale``
        in the static solver's load stepping.
    parts : list
        Extra coordinate blocks (rigid bodies), each with ``offset``, ``n``, ``mass``,
        ``forces(q, v, t)`` and ``jacobians(q, v, t)``.
    linear : {"auto", "dense", "banded", "sparse"}
        Algebra of the iteration matrix; ``auto`` takes banded where the reordered band is
        narrow (``BAND_WIDENING``), else dense up to ``DENSE_LIMIT`` unknowns, else sparse.
        The choice is ``self.linear``; ``self.sparse`` is True unless it is dense.
    force_elements : list
        Applied forces that depend on the state anywhere in q (springs, contact), each
        with ``forces(q, v, t) -> Q`` (n,) and ``jacobians(q, v, t) -> (Q, rows, cols, K, C)``:
        ``K = -dQ/dq`` and ``C = -dQ/dv`` as COO values on (rows, cols).
    """

    def __init__(self, cable, q0, constraints=(), loads=None, parts=(), linear="auto",
                 force_elements=()):
        self.cable = cable
        self.parts = list(parts)
        self.force_elements = list(force_elements)
        self.n = cable.n + sum(p.n for p in self.parts)
        self.q0 = np.asarray(q0, float).copy()
        self.constraints = list(constraints)
        self.m = sum(c.m for c in self.constraints)
        self.loads = np.zeros(self.n) if loads is None else np.asarray(loads, float)
        blocks = [cable.mass_sparse()] + [sp.csc_matrix(p.mass) for p in self.parts]
        self.M_sp = sp.block_diag(blocks, format="csc")
        #: the cable's mass matrix, a scalar matrix S times I3 (``Cable``: element masses
        #: ``mass (x) I3``), as S's band by columns, (cable.n / 3, 2 b + 1):
        #: ``M[3 a + i, 3 c + i] = S[a, c] = M_band[c, b + a - c]``
        self.M_band = _scalar_band(blocks[0])
        #: the columns each constraint row may touch (CSR: ``B_cols[B_ptr[k]:B_ptr[k+1]]``)
        self.B_ptr, self.B_cols = self._constraint_pattern()
        self.layout = None
        # a fixed pattern: no force elements, no constraint whose columns move (a sliding
        # guide's follow the element it is in)
        fixed = not any(getattr(c, "moving_cols", False) for c in self.constraints)
        if linear in ("auto", "banded") and not self.force_elements and fixed:
            self.layout = self._kkt_layout()
        self.linear = self._choose_linear(linear)
        #: True unless dense algebra is used: then nothing n x n is ever dense
        self.sparse = self.linear != "dense"
        # the dense mass matrix only where dense algebra is used (a large mesh would not fit)
        self.M = None if self.sparse else self.M_sp.toarray()
        if self.linear == "banded":
            self._band_index()
        self._B = None

    # --- linear algebra layout -----------------------------------------------------------
    def _choose_linear(self, linear):
        """``"dense"``, ``"banded"`` or ``"sparse"`` from the scene's ``solver.linear``."""
        N = self.n + self.m
        if linear == "banded" and self.layout is None:
            raise ValueError("banded linear algebra needs a known pattern (no force elements, "
                             "no sliding guides)")
        if linear != "auto":
            return linear
        if self.layout is not None:
            h = self.layout.kl
            local = max([self.cable.band] + [p.n for p in self.parts])
            # band storage (3 h + 1 rows) no larger than the dense matrix, and narrow
            if 3 * h + 1 <= N and h <= BAND_WIDENING * local:
                return "banded"
        return "dense" if N <= DENSE_LIMIT else "sparse"

    def _constraint_pattern(self):
        """CSR ``(ptr, cols)``: every row of a constraint may touch all of its ``cols``."""
        ptr, cols = [0], []
        for c in self.constraints:
            for _ in range(c.m):
                cols.append(np.asarray(c.cols, np.int64))
                ptr.append(ptr[-1] + len(c.cols))
        cols = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        return np.array(ptr, np.int64), cols

    def _cable_pattern(self):
        """(rows, cols) of the cable's element matrices, in ``Cable.scatter_coo`` order."""
        cab = self.cable
        kk = cab.element.element_dofs.shape[1]
        r, c, _ = cab.scatter_coo(np.zeros((cab.n_elements, kk, kk)))
        return r, c

    def _coordinate_pattern(self):
        """(rows, cols) of the coordinate block: cable elements, bodies, constraint
        Hessians (nonlinear constraints)."""
        r, c = self._cable_pattern()
        rows, cols = [r], [c]
        for p in self.parts:
            idx = np.arange(p.offset, p.offset + p.n)
            rows.append(np.repeat(idx, p.n)), cols.append(np.tile(idx, p.n))
        for con in self.constraints:
            if not con.linear:
                k = len(con.cols)
                rows.append(np.repeat(con.cols, k)), cols.append(np.tile(con.cols, k))
        return np.concatenate(rows), np.concatenate(cols)

    def _kkt_layout(self):
        rows, cols = self._coordinate_pattern()
        return kkt_layout(self.n, rows, cols, [(c.m, c.cols) for c in self.constraints])

    def _band_index(self):
        """Band-storage indices of every entry the banded iteration matrix adds."""
        L, n = self.layout, self.n
        self._bi_cable = L.flat(*self._cable_pattern())
        self._bi_parts = [L.flat(np.repeat(np.arange(p.offset, p.offset + p.n), p.n),
                                 np.tile(np.arange(p.offset, p.offset + p.n), p.n))
                          for p in self.parts]
        lam_rows = np.repeat(n + np.arange(self.m), np.diff(self.B_ptr))
        # B and B^T, in the order of the constraints' flattened Jacobians (row by row)
        self._bi_J = np.concatenate([L.flat(lam_rows, self.B_cols),
                                     L.flat(self.B_cols, lam_rows)])
        Mc = self.M_sp.tocoo()
        self._band_M = L.assemble(L.flat(Mc.row, Mc.col), Mc.data).T.copy()

    # --- forces --------------------------------------------------------------------------
    def forces(self, q, v, t, load_scale=1.0):
        """Applied minus internal generalized forces ``Q``, shape (n,)."""
        nc = self.cable.n
        fint = self.cable.internal_force(q[:nc], v[:nc] if v is not None else None)
        if not self.parts and not self.force_elements:
            return load_scale * self.loads - fint
        Q = load_scale * self.loads
        Q[:nc] -= fint
        for p in self.parts:
            sl = slice(p.offset, p.offset + p.n)
            Q[sl] += p.forces(q[sl], None if v is None else v[sl], t)
        for fe in self.force_elements:
            Q += fe.forces(q, v, t)
        return Q

    # --- constraints ---------------------------------------------------------------------
    def phi(self, q, t):
        """Stacked constraint violations, shape (m,)."""
        if not self.constraints:
            return np.zeros(0)
        return np.concatenate([c.phi(q, t) for c in self.constraints])

    def gamma(self, q, v, t):
        """Stacked acceleration right-hand sides, shape (m,)."""
        if not self.constraints:
            return np.zeros(0)
        return np.concatenate([c.gamma(q, v, t) for c in self.constraints])

    def phi_q(self, q, t):
        """Constraint Jacobian, dense (m, n)."""
        J = np.zeros((self.m, self.n))
        r = 0
        for c in self.constraints:
            J[r: r + c.m, c.cols] = c.jac(q, t)
            r += c.m
        return J

    @property
    def linear_constraints(self):
        """True when every constraint is linear in q (``phi = B(t) q - g(t)``)."""
        return all(c.linear for c in self.constraints)

    def linear_system(self, t):
        """Dense ``(B, g)`` with ``phi(q, t) = B q - g`` (only if ``linear_constraints``).

        Rows of constraints whose B does not change (``constant_B``) are written once.
        """
        if self._B is None:
            self._B = np.zeros((self.m, self.n))
            self._B_done = set()
        B = self._B
        g = np.empty(self.m)
        r = 0
        for c in self.constraints:
            Bc, gc = c.linear_rows(t)
            if id(c) not in self._B_done:
                B[r: r + c.m, c.cols] = Bc
                if c.constant_B:
                    self._B_done.add(id(c))
            g[r: r + c.m] = gc
            r += c.m
        return B, g

    # --- iteration matrix ----------------------------------------------------------------
    def iteration_matrix(self, q, v, t, cm, ck, cc, lam=None):
        """``[[cm M + cc C + ck (K + H), phi_q^T], [phi_q, 0]]`` and the forces ``Q``.

        ``K = -dQ/dq``, ``C = -dQ/dv``, ``H = d(phi_q^T lam)/dq``.  Dense ndarray,
        ``BandMatrix`` or CSC, by ``self.linear``.
        """
        cab = self.cable
        nc, n, m = cab.n, self.n, self.m
        qc = q[:nc]
        vc = None if v is None else v[:nc]
        fint, Ke, Ce = cab.internal_force_jacobians(qc, vc)
        blk = ck * Ke if (Ce is None or cc == 0.0) else ck * Ke + cc * Ce
        Q = self.loads.copy()
        Q[:nc] -= fint
        if not self.sparse:
            J = self.phi_q(q, t)
            A = np.zeros((n + m, n + m))
            A[:n, :n] = cm * self.M
            # The cable block is scattered into its own contiguous array: the 4-D node view
            # that makes scattering loop-free needs contiguous memory.
            A[:nc, :nc] += cab.scatter_dense(blk)
            for p in self.parts:
                sl = slice(p.offset, p.offset + p.n)
                Qp, Kp, Cp = p.jacobians(q[sl], None if v is None else v[sl], t)
                Q[sl] += Qp
                A[sl, sl] += ck * Kp + cc * Cp
            for fe in self.force_elements:
                Qf, r, c, Kf, Cf = fe.jacobians(q, v, t)
                Q += Qf
                np.add.at(A, (r, c), ck * Kf + cc * Cf)
            self._add_hessians(A, q, t, lam, ck)
            A[:n, n:] = J.T
            A[n:, :n] = J
            return A, Q
        if self.linear == "banded":
            return self._band_matrix(q, v, t, cm, ck, cc, lam, blk, Q), Q
        # Sparse path: every block as COO triplets; nothing of size n x n is ever dense.
        rows, cols, vals = [], [], []
        r0, c0, v0 = cab.scatter_coo(blk)
        rows.append(r0), cols.append(c0), vals.append(v0)
        for p in self.parts:
            sl = slice(p.offset, p.offset + p.n)
            Qp, Kp, Cp = p.jacobians(q[sl], None if v is None else v[sl], t)
            Q[sl] += Qp
            idx = np.arange(p.offset, p.offset + p.n)
            rows.append(np.repeat(idx, p.n)), cols.append(np.tile(idx, p.n))
            vals.append((ck * Kp + cc * Cp).ravel())
        for c, H in self._hessians(q, t, lam):
            k = len(c.cols)
            rows.append(np.repeat(c.cols, k)), cols.append(np.tile(c.cols, k))
            vals.append((ck * H).ravel())
        for fe in self.force_elements:
            Qf, r, c, Kf, Cf = fe.jacobians(q, v, t)
            Q += Qf
            rows.append(r), cols.append(c), vals.append(ck * Kf + cc * Cf)
        Kc = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(n, n))
        Js = self.phi_q_sparse(q, t)
        A = sp.bmat([[cm * self.M_sp + Kc, Js.T], [Js, None]], format="csc")
        return A, Q

    def _band_matrix(self, q, v, t, cm, ck, cc, lam, blk, Q):
        """The iteration matrix in band storage (adds the bodies' forces into Q)."""
        L = self.layout
        idx, vals = [self._bi_cable], [blk.ravel()]
        for p, bi in zip(self.parts, self._bi_parts):
            sl = slice(p.offset, p.offset + p.n)
            Qp, Kp, Cp = p.jacobians(q[sl], None if v is None else v[sl], t)
            Q[sl] += Qp
            idx.append(bi), vals.append((ck * Kp + cc * Cp).ravel())
        for c, H in self._hessians(q, t, lam):
            k = len(c.cols)
            idx.append(L.flat(np.repeat(c.cols, k), np.tile(c.cols, k)))
            vals.append((ck * H).ravel())
        if self.m:
            Jv = np.concatenate([np.asarray(c.jac(q, t)).ravel() for c in self.constraints])
            idx.append(self._bi_J), vals.append(np.concatenate([Jv, Jv]))
        ab = L.assemble(np.concatenate(idx), np.concatenate(vals), base=cm * self._band_M)
        return BandMatrix(L, ab)

    def phi_q_sparse(self, q, t):
        """Constraint Jacobian, CSR (m, n)."""
        rows, cols, vals = [np.zeros(0, int)], [np.zeros(0, int)], [np.zeros(0)]
        r = 0
        for c in self.constraints:
            Jc = np.asarray(c.jac(q, t))
            k = len(c.cols)
            rows.append(np.repeat(np.arange(r, r + c.m), k))
            cols.append(np.tile(c.cols, c.m))
            vals.append(Jc.ravel())
            r += c.m
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                     np.concatenate(cols))), shape=(self.m, self.n))

    def _hessians(self, q, t, lam):
        """``(constraint, H)`` of every nonlinear constraint's ``d(phi_q^T lam)/dq`` block."""
        if lam is None:
            return
        r = 0
        for c in self.constraints:
            H = c.hess(q, t, lam[r: r + c.m])
            if H is not None:
                yield c, H
            r += c.m

    def _add_hessians(self, A, q, t, lam, ck):
        for c, H in self._hessians(q, t, lam):
            A[np.ix_(c.cols, c.cols)] += ck * H

    # --- constraint forces ---------------------------------------------------------------
    @property
    def force_slices(self):
        """Constraint (by ``id``) -> ``(rows, slice)``: its multiplier rows and where its
        generalized forces on its own coordinates (``c.cols``, in that order) sit in the flat
        vector of ``constraint_forces``."""
        if getattr(self, "_force_slices", None) is None:
            out, r, k = {}, 0, 0
            for c in self.constraints:
                out[id(c)] = (slice(r, r + c.m), slice(k, k + len(c.cols)))
                r, k = r + c.m, k + len(c.cols)
            self._force_slices, self.n_forces = out, k
        return self._force_slices

    def constraint_forces(self, q, t, lam):
        """Generalized forces ``-phi_q^T lam`` that each constraint applies on its own
        coordinates, flat (``force_slices``); q (n,) and lam (m,) of one state."""
        slices = self.force_slices
        out = np.zeros(self.n_forces)
        for c in self.constraints:
            rows, sl = slices[id(c)]
            out[sl] = -(np.asarray(c.jac(q, t)).T @ lam[rows])
        return out


def _scalar_band(M):
    """The band by columns of S where ``M = S (x) I3`` (checked), ``(n / 3, 2 b + 1)`` with
    ``S[a, c]`` at ``[c, b + a - c]``, b the half bandwidth of S."""
    S = sp.csc_matrix(M[0::3, 0::3])
    if abs(sp.kron(S, sp.eye(3)) - M).max() != 0.0:
        raise ValueError("the mass matrix is not a scalar matrix times I3")
    C = S.tocoo()
    b = int(np.max(np.abs(C.col - C.row))) if C.nnz else 0
    out = np.zeros((S.shape[1], 2 * b + 1))
    np.add.at(out, (C.col, b + C.row - C.col), C.data)
    return out
