"""A sliding guide: the cable passes through a guide on a link, free to slide along itself.

The ANCF sliding joint of Sugiyama, Escalona & Shabana (2003), "Formulation of
three-dimensional joint constraints using the absolute nodal coordinates", Nonlinear Dyn.
31, and Chrono's ``ChLinkBeamIGAslider``: the arc length ``s`` of the material point at the
guide is a generalized coordinate (``SlideCoordinate``, massless: the cable's inertia is in
its own coordinates), and

    r(s, q) - p(t) = 0                        3 rows: that point is at the guide point;
    n_k(t) . r_x(s, q) = 0,   k = 1, 2        its tangent along the guide axis a (n_k normal
                                              to a), or for ancf3333 (no r_x) its section
    a(t) . r_y(s, q) = a(t) . r_z(s, q) = 0   normal to a.

So the guide removes 5 - 1 = 4 degrees of freedom: the cable keeps sliding and turning about
its axis.  The rows are nonlinear in (q, s) through the shape functions' dependence on
``xi(s)``; the Jacobian, the Hessian term ``d(phi_q^T lam)/d(q, s)`` and the acceleration
right-hand side follow from the exact s-derivatives of the weights (``ElementMaps``),
checked against finite differences in the tests.  Frictionless: the s-row of the
equilibrium, ``phi_s^T lam = 0``, says that the guide applies no force along the cable
(its axial force is then the configurational force ``M^2 / (2 EI)`` of a curved cable
leaving a sleeve, Bigoni et al. 2015, which the curvature term of ``phi_s`` carries).

The constraint acts on the coordinates of the element the guide is in: ``cols`` follow
``s`` (they are set by every evaluation from the ``q`` it is given, before the arrays it
returns, so callers reading ``cols`` after a call get the matching columns).  The guide is
on a prescribed frame (the ground or a driven link).
"""

import numpy as np

from cable_sim.mechanics.constraints.dot import Role
from cable_sim.mechanics.frames import cross


#: Fraction of an element beyond its ends within which the guide keeps its last element
#: during the evaluations at one time.
HYSTERESIS = 0.1


class SlideCoordinate:
    """A massless coordinate block of one coordinate (a guide's arc length), a model part."""

    n = 1

    def __init__(self, name, offset):
        self.name, self.offset = name, offset
        self.mass = np.zeros((1, 1))

    def forces(self, q, v, t):
        """No applied force on the arc length."""
        return np.zeros(1)

    def jacobians(self, q, v, t):
        """Zero force and Jacobians."""
        return np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1))


class SlidingGuide:
    """Rows of a sliding guide (see the module docstring).

    Parameters
    ----------
    maps : cable_sim.mechanics.routing.ElementMaps
    chain : int
    s_index : int
        Index of the arc-length coordinate in q.
    frame : object with ``state(t)`` (a prescribed frame)
    c_local, R_local : (3,), (3, 3)
        Guide point and frame (columns: axis a, then two normals) in the frame's axes.
    """

    linear = False
    constant_B = False
    #: ``cols`` follow the element the guide is in: no fixed pattern (``Model``'s band
    #: layout is computed once from the constraints' columns)
    moving_cols = True

    def __init__(self, maps, chain, s_index, frame, c_local, R_local, name="guide", link=None,
                 align=True):
        self.maps, self.cable = maps, maps.cable
        self.chain, self.s_index, self.frame = chain, s_index, frame
        self.c_local, self.R_local = np.asarray(c_local, float), np.asarray(R_local, float)
        self.name = name
        self.role = Role("guide", link=link)
        first = sum(sh.elements for sh in self.cable.shapes[:chain])
        self._elements = (first, first + self.cable.shapes[chain].elements)
        self.align = align
        if not align:
            self.vec, self.axes = None, []
        elif self.cable.has_vector("r_x"):
            self.vec, self.axes = "r_x", [1, 2]
        else:
            self.vec, self.axes = None, [0]
        comp = ["x", "y", "z"]
        self.names = [f"{name}.r.{c}" for c in comp]
        if self.vec == "r_x":
            self.names += [f"{name}.n1.r_x", f"{name}.n2.r_x"]
        elif align:
            self.names += [f"{name}.a.r_y", f"{name}.a.r_z"]
        self.m = len(self.names)
        self._k, self._t = None, None
        self._locate(0.0)

    # --- where the guide is on the cable -------------------------------------------------
    def _locate(self, s, t=None):
        cab = self.cable
        shape = cab.shapes[self.chain]
        h = shape.length / shape.elements
        k = int(np.clip(np.floor(s / h), 0, shape.elements - 1))
        last = self._k
        if (last is not None and last != k and t is not None and t == self._t
                and (last - HYSTERESIS) * h <= s <= (last + 1 + HYSTERESIS) * h):
            # within one time (a step's Newton iterations) and near a node, keep the element
            # of the last evaluation (its polynomial a little beyond its end): the fields'
            # derivatives jump at nodes, and an iterate hopping between the two elements
            # cycles instead of converging; a new time takes the element s is in
            k = last
        self._k, self._t = k, t
        e = self._elements[0] + k
        self.cols = np.concatenate([self.maps.cols(e), [self.s_index]]).astype(int)
        return e, (s - k * h) / h

    def _eval(self, q, t, order=2):
        """Fields at the guide: element, xi, X (k, 3), and the weights of r, the tangent
        vectors and their s-derivatives up to ``order + 1``."""
        s = float(q[self.s_index])
        e, xi = self._locate(s, t)
        X = q[self.maps.cols(e)].reshape(-1, 3)
        W = {v: [self.maps.weights(e, xi, v, d) for d in range(order + 1)]
             for v in (["r"] + (["r_x"] if self.vec == "r_x" else [])
                       + (["r_y", "r_z"] if self.vec is None and self.align else []))}
        return e, xi, X, W

    def _guide(self, t):
        """Guide point, its acceleration, the row axes u_k and their two time derivatives."""
        st = self.frame.state(t)
        d = st.R @ self.c_local
        wd = cross(st.w, d)
        p = st.p + d
        acc = st.a + cross(st.alpha, d) + cross(st.w, wd)
        U = []
        for k in self.axes:
            u = st.R @ self.R_local[:, k]
            wu = cross(st.w, u)
            U.append((u, wu, cross(st.alpha, u) + cross(st.w, wu)))
        return p, acc, U

    def _terms(self, W):
        """``(vector name, u index)`` of every orientation row."""
        if self.vec == "r_x":
            return [("r_x", 0), ("r_x", 1)]
        if self.align:
            return [("r_y", 0), ("r_z", 0)]
        return []

    # --- the constraint interface --------------------------------------------------------
    def phi(self, q, t):
        """Row values."""
        _, _, X, W = self._eval(q, t, 0)
        p, _, U = self._guide(t)
        out = list(W["r"][0] @ X - p)
        for vec, k in self._terms(W):
            out.append(U[k][0] @ (W[vec][0] @ X))
        return np.array(out)

    def jac(self, q, t):
        """d phi / d q[cols], shape (m, 3k + 1) (the last column is s)."""
        _, _, X, W = self._eval(q, t, 2)
        _, _, U = self._guide(t)
        k3 = 3 * X.shape[0]
        J = np.zeros((self.m, k3 + 1))
        J[:3, :k3] = np.kron(W["r"][0][None, :], np.eye(3))
        J[:3, k3] = W["r"][1] @ X
        for r, (vec, k) in enumerate(self._terms(W)):
            u = U[k][0]
            J[3 + r, :k3] = np.kron(W[vec][0], u)
            J[3 + r, k3] = u @ (W[vec][1] @ X)
        return J

    def hess(self, q, t, lam):
        """d(phi_q^T lam)/dq on cols: the couplings through s (the rows are linear in q at
        fixed s)."""
        _, _, X, W = self._eval(q, t, 2)
        _, _, U = self._guide(t)
        k3 = 3 * X.shape[0]
        H = np.zeros((k3 + 1, k3 + 1))
        col = np.kron(W["r"][1], lam[:3])
        ss = lam[:3] @ (W["r"][2] @ X)
        for r, (vec, k) in enumerate(self._terms(W)):
            u = U[k][0]
            col = col + lam[3 + r] * np.kron(W[vec][1], u)
            ss += lam[3 + r] * (u @ (W[vec][2] @ X))
        H[:k3, k3] = col
        H[k3, :k3] = col
        H[k3, k3] = ss
        return H

    def gamma(self, q, v, t):
        """Acceleration right-hand side ``-(phi_q v)_q v - 2 phi_qt v - phi_tt``."""
        _, _, X, W = self._eval(q, t, 2)
        _, acc, U = self._guide(t)
        Xd = v[self.maps.cols(self._locate(float(q[self.s_index]), t)[0])].reshape(-1, 3)
        sd = float(v[self.s_index])
        out = [-(2.0 * sd * (W["r"][1] @ Xd) + sd * sd * (W["r"][2] @ X)) + acc]
        out = list(out[0])
        for vec, k in self._terms(W):
            u, ud, udd = U[k]
            val = W[vec][0] @ X
            vdot = W[vec][0] @ Xd + sd * (W[vec][1] @ X)
            quad = 2.0 * sd * (W[vec][1] @ Xd) + sd * sd * (W[vec][2] @ X)
            out.append(-(udd @ val + 2.0 * (ud @ vdot) + u @ quad))
        return np.array(out)

    # --- outputs -------------------------------------------------------------------------
    def position(self, q):
        """The arc length at the guide, m."""
        return float(q[self.s_index])

    def anchor_point(self, q, t):
        """The guide point in the world."""
        st = self.frame.state(t)
        return st.p + st.R @ self.c_local

    def hold_rotation(self, q, t):
        """The guide frame (columns: axis, normals) in the world."""
        return self.frame.state(t).R @ self.R_local

    def reaction(self, q, t, lam):
        """Force and torque (about the guide point) the guide applies to the cable, world."""
        F = -np.asarray(lam[:3], float)
        tau = np.zeros(3)
        _, _, X, W = self._eval(q, t, 0)
        _, _, U = self._guide(t)
        for r, (vec, k) in enumerate(self._terms(W)):
            tau += lam[3 + r] * cross(U[k][0], W[vec][0] @ X)
        return F, tau
