"""Penalty contact of the cable with rigid shapes (robot links, the ground), a force element.

The cable is sampled at ``points`` material points per element (``xi = (j + 1/2) / points``),
each a sphere of the cable's radius standing for ``l_e / points`` of its length.  Against
every shape (``contact_geometry``), a point whose distance ``d`` to the surface is below the
radius gets the normal force ``N = k g - c (n . w)`` (``g`` the penetration, ``w`` the
velocity relative to the shape's surface there; per point ``k = stiffness l_e / points``, a
foundation modulus per metre of cable, so refining the mesh keeps the force per length)
and regularised Coulomb friction ``-mu N v_t / sqrt(|v_t|^2 + eps^2)``.  The generalized
force is ``N_I^T f`` on the element's nodal vectors, and its Jacobians follow from the
point Jacobians ``Kx``, ``Cv`` (exact, ``contact_geometry``) as ``w_I w_J Kx``.  Shapes move
with prescribed frames (the ground or driven links): the force on each link is reported
(the ``contact:<link>`` outputs); it does not enter the robot's inverse dynamics (the drive
torques), a stated limit.

The point kernel is compiled (``_contact_numba.contact_points``); ``kernels = "numpy"`` runs
the vectorised reference (tested equal).
"""

import numpy as np

from cable_sim.mechanics.forces import contact_geometry as geo


class ContactShape:
    """A primitive shape on a prescribed frame (``frame.state(t)``), pose ``(p, R)`` in it."""

    def __init__(self, kind, radius=0.0, length=0.0, size=(0.0, 0.0, 0.0), frame=None, p=None,
                 R=None, link=None, name=""):
        self.kind = geo.KINDS[kind] if isinstance(kind, str) else int(kind)
        self.params = np.array([radius, 0.5 * length, *(0.5 * np.asarray(size, float))])
        self.frame, self.link, self.name = frame, link, name
        self.p = np.zeros(3) if p is None else np.asarray(p, float)
        self.R = np.eye(3) if R is None else np.asarray(R, float)

    def row(self, t):
        """(24,) kernel row at ``t``: kind, params, world origin, rotation, velocities."""
        st = self.frame.state(t)
        d = st.R @ self.p
        return np.concatenate([[self.kind], self.params, st.p + d, (st.R @ self.R).ravel(),
                               st.v + np.cross(st.w, d), st.w])


class PenaltyContact:
    """Contact forces between the cable and ``shapes`` (see the module docstring)."""

    def __init__(self, cable, maps, shapes, radius, stiffness, damping=0.0, friction=0.0,
                 slip_velocity=1e-3, points=4, kernels="numba", exclude=None):
        self.cable, self.shapes = cable, list(shapes)
        self.radius, self.mu, self.eps = float(radius), float(friction), float(slip_velocity)
        ne = cable.n_elements
        e = np.repeat(np.arange(ne), points)
        xi = np.tile((np.arange(points) + 0.5) / points, ne)
        if exclude is not None:
            # points a hold defines (within a few thicknesses of a clip): no contact there
            s = cable.element_start[e] + xi * cable.element.lengths[e]
            keep = ~exclude(cable.element_chain[e], s)
            e, xi = e[keep], xi[keep]
        self.element = e                                             # (P,) element of each point
        self.W = np.array([maps.weights(int(a), float(b), "r") for a, b in zip(e, xi)])
        self.dofs = cable.element.element_dofs[e]                    # (P, 3k)
        share = cable.element.lengths[e] / points
        self.k, self.c = stiffness * share, damping * share
        if kernels not in ("numba", "numpy"):  # "auto" is the run's to resolve
            raise ValueError(f"contact kernels {kernels!r}: 'numba' or 'numpy'")
        self.kernels = kernels
        #: multiplies the force (the mounting ramps it from 0 to 1)
        self.scale = 1.0
        self.last = None

    def points(self, q, v):
        """Positions and velocities of the contact points (P, 3)."""
        P, kk = self.dofs.shape
        X = q[self.dofs].reshape(P, kk // 3, 3)
        x = np.einsum("pi,pia->pa", self.W, X)
        if v is None:
            return x, np.zeros_like(x)
        return x, np.einsum("pi,pia->pa", self.W, v[self.dofs].reshape(P, kk // 3, 3))

    def evaluate(self, q, v, t):
        """``f, Kx, Cv`` (P, 3[, 3]), penetration (P,) and the force of each shape (S, 3)."""
        x, w = self.points(q, v)
        rows = np.array([s.row(t) for s in self.shapes]).reshape(-1, 24)
        if self.kernels == "numba":
            from cable_sim.mechanics.forces._contact_numba import contact_points
            P, S = len(x), len(rows)
            f, Kx, Cv = np.zeros((P, 3)), np.zeros((P, 3, 3)), np.zeros((P, 3, 3))
            gap, sf = np.zeros(P), np.zeros((S, 3))
            contact_points(x, w, rows, self.radius, self.k, self.c, self.mu, self.eps, f, Kx,
                           Cv, gap, sf)
        else:
            f, Kx, Cv, gap, sf = self._numpy(x, w, rows)
        self.last = (t, gap, sf)
        s = self.scale
        return s * f, s * Kx, s * Cv, gap, s * sf

    def _numpy(self, x, w, rows):
        P = len(x)
        f, Kx, Cv = np.zeros((P, 3)), np.zeros((P, 3, 3)), np.zeros((P, 3, 3))
        gap, sf = np.full(P, -1e300), np.zeros((len(rows), 3))
        for j, r in enumerate(rows):
            org, Rm, vs, om = r[6:9], r[9:18].reshape(3, 3), r[18:21], r[21:24]
            dx = x - org
            d, n, G = geo.distance(int(r[0]), r[1:6], dx @ Rm)
            n, G = n @ Rm.T, Rm @ G @ Rm.T
            rel = w - (vs + np.cross(om, dx))
            fj, Kj, Cj, g = geo.penalty(d, n, G, rel, om, self.radius, self.k, self.c, self.mu,
                                        self.eps)
            f, Kx, Cv = f + fj, Kx + Kj, Cv + Cj
            gap = np.maximum(gap, g)
            sf[j] = fj.sum(axis=0)
        return f, Kx, Cv, gap, sf

    def forces(self, q, v, t):
        """Generalized contact force (n,)."""
        f = self.evaluate(q, v, t)[0]
        Q = np.zeros(len(q))
        np.add.at(Q, self.dofs, np.einsum("pi,pa->pia", self.W, f).reshape(len(f), -1))
        return Q

    def jacobians(self, q, v, t):
        """``(Q, rows, cols, K, C)`` with ``K = -dQ/dq``, ``C = -dQ/dv`` on active points."""
        f, Kx, Cv, gap, _ = self.evaluate(q, v, t)
        Q = np.zeros(len(q))
        np.add.at(Q, self.dofs, np.einsum("pi,pa->pia", self.W, f).reshape(len(f), -1))
        on = np.flatnonzero(np.any(Kx != 0, axis=(1, 2)) | np.any(Cv != 0, axis=(1, 2)))
        if not len(on):
            z = np.zeros(0, int)
            return Q, z, z, np.zeros(0), np.zeros(0)
        W, D = self.W[on], self.dofs[on]
        kk = D.shape[1]

        def blocks(M):
            return np.einsum("pi,pab,pj->piajb", W, M[on], W).reshape(len(on), kk, kk)
        rows = np.repeat(D, kk, axis=1).ravel()
        cols = np.tile(D, (1, kk)).ravel()
        return Q, rows, cols, blocks(Kx).ravel(), blocks(Cv).ravel()

    def penetration(self):
        """The largest penetration at the last evaluation, m (negative: a clearance)."""
        return float(self.last[1].max()) if self.last is not None else float("-inf")
