"""The assembled multibody model: coordinates, mass, forces, constraints, iteration matrix.

The integrator and the static solver see only this interface (STYLE: solver protocol):
``n`` coordinates ``q`` with a constant mass matrix, applied-minus-internal forces
``Q(q, v, t)`` with Jacobians, and the stacked constraints ``phi(q, t) = 0`` with
multipliers ``lam`` (paper Eq. 12: ``M q'' + phi_q^T lam = Q``).
"""

import numpy as np
import scipy.sparse as sp

#: Above this many unknowns (coordinates + multipliers) the iteration matrix is sparse.
#: The crossover was measured by benchmarks/bench_linear.py (see README).
DENSE_LIMIT = 300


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
        self.sparse = {"auto": self.n + self.m > DENSE_LIMIT, "dense": False,
                       "sparse": True}[linear]
        blocks = [cable.mass_sparse()] + [sp.csc_matrix(p.mass) for p in self.parts]
        self.M_sp = sp.block_diag(blocks, format="csc")
        # the dense mass matrix only where dense algebra is used (a large mesh would not fit)
        self.M = None if self.sparse else self.M_sp.toarray()
        self._B = None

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

        ``K = -dQ/dq``, ``C = -dQ/dv``, ``H = d(phi_q^T lam)/dq``.  Dense ndarray or CSC,
        by ``self.sparse``.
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
