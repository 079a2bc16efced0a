"""Joints as rows of dot products of vectors affine in the coordinates.

Every joint here is built from rows of the form

    phi = sum_k c_k(t) (x_k . y_k) + s(t)

where each vector x is affine in the coordinates, ``x = X q[cols] + f(t)``: body points and
axes in natural coordinates, ANCF nodal vectors, and the points and axes of prescribed
frames (``X = 0``, ``f(t)`` from the frame's motion) are all of this kind.  The Jacobian, the
Hessian term and the acceleration right-hand side follow generically.

Every constraint offers the integrator the same small interface:

* ``m`` rows on the global coordinates ``cols`` (an index array);
* ``phi(q, t)`` (m,), ``jac(q, t)`` (m, len(cols)) = d phi / d q[cols];
* ``gamma(q, v, t)`` (m,): ``-(phi_q v)_q v - 2 phi_qt v - phi_tt`` (paper Eq. 11);
* ``hess(q, t, lam)``: d(phi_q^T lam)/dq on cols, or None when phi is linear in q;
* ``linear`` (and then ``linear_rows(t) -> (B, g)`` with ``phi = B q[cols] - g``);
* ``names`` of the rows and a ``role`` saying what the joint is (for its reactions).
"""

from dataclasses import dataclass

import numpy as np

from cable_sim.mechanics.frames import cross


@dataclass(frozen=True)
class Role:
    """What a constraint is, for reporting its reaction.

    ``kind``: ``clamp`` or ``bracket`` (a cable node held by ``link``, the node's coordinates
    at ``node``), ``joint`` (a robot joint; the child's anchor ``child``; ``drive``: its
    last row drives the joint and its multiplier is minus the motor torque), ``body``
    (a rigid body's orthonormality rows), ``junction`` (cable-to-cable), ``hold``.
    """

    kind: str
    link: str = None
    node: int = None
    child: object = None
    drive: bool = False


def perpendiculars(u):
    """Two unit vectors perpendicular to ``u`` and to each other."""
    u = u / np.linalg.norm(u)
    a = np.eye(3)[np.argmin(np.abs(u))]
    n1 = cross(u, a)
    n1 /= np.linalg.norm(n1)
    return n1, cross(u, n1)


class Anchor:
    """Where a joint attaches: a prescribed frame, a natural-coordinate body or a cable node.

    ``point(x)`` and ``direction(d)`` return ``(cols, X, f)``: global columns, the (3, len)
    matrix on them, and ``f(t) -> (f, f_dot, f_ddot)`` or None.  A node anchor knows the
    offsets of its nodal vectors (``vectors``: name -> offset).
    """

    def __init__(self, kind, frame=None, offset=None, com=None, name="", vectors=None):
        self.kind, self.frame, self.offset, self.name = kind, frame, offset, name
        self.com = np.zeros(3) if com is None else np.asarray(com, float)
        self.vectors = dict(vectors or {})

    @classmethod
    def of_frame(cls, frame, name="ground"):
        """A prescribed frame (ground, a fully driven link)."""
        return cls("frame", frame=frame, name=name)

    @classmethod
    def of_body(cls, body, com, name):
        """A natural-coordinate body at ``body.offset``; ``com`` in link axes from the link origin."""
        return cls("body", offset=body.offset, com=com, name=name)

    @classmethod
    def of_node(cls, cable, offset, name="node"):
        """A cable node whose coordinates start at ``offset``."""
        vecs = {v: cable.vector_offset(offset, v) for v in cable.element.vectors}
        return cls("node", offset=offset, name=name, vectors=vecs)

    def point(self, x):
        """A point at local coordinates ``x`` (link frame for bodies and frames)."""
        if self.kind == "node":
            return self.offset + np.arange(3), np.eye(3), None
        x = np.asarray(x, float)
        if self.kind == "frame":
            fr = self.frame

            def f(t):
                st = fr.state(t)
                d = st.R @ x
                wd = cross(st.w, d)
                return st.p + d, st.v + wd, st.a + cross(st.alpha, d) + cross(st.w, wd)
            return np.zeros(0, int), np.zeros((3, 0)), f
        xb = x - self.com
        X = np.hstack([np.eye(3)] + [xb[k] * np.eye(3) for k in range(3)])
        return self.offset + np.arange(12), X, None

    def direction(self, d):
        """A body-fixed direction ``d`` (local axes), or a node's nodal vector ``d`` (name)."""
        if self.kind == "node":
            return self.vectors[d] + np.arange(3), np.eye(3), None
        d = np.asarray(d, float)
        if self.kind == "frame":
            fr = self.frame

            def f(t):
                st = fr.state(t)
                u = st.R @ d
                wu = cross(st.w, u)
                return u, wu, cross(st.alpha, u) + cross(st.w, wu)
            return np.zeros(0, int), np.zeros((3, 0)), f
        X = np.hstack([np.zeros((3, 3))] + [d[k] * np.eye(3) for k in range(3)])
        return self.offset + np.arange(12), X, None

    def rotation(self, q, t):
        """Current rotation (world from local) of a frame or body anchor."""
        if self.kind == "frame":
            return self.frame.state(t).R
        return q[self.offset + 3: self.offset + 12].reshape(3, 3).T

    def position(self, q, t, x=(0.0, 0.0, 0.0)):
        """World position of local point ``x``."""
        cols, X, f = self.point(x)
        p = X @ q[cols] if len(cols) else np.zeros(3)
        return p + (f(t)[0] if f else 0.0)


def constant(c):
    """A coefficient ``c(t) = c`` with its two time derivatives."""
    return lambda t: (c, 0.0, 0.0)


class DotConstraint:
    """Rows ``sum_k c_k(t) x_k . y_k + s(t) = 0`` over affine vectors (see above).

    Parameters
    ----------
    vectors : list of list of (sign, (cols, X, f))
        Each vector is a signed sum of anchor points/directions.
    rows : list of (terms, s)
        ``terms`` a list of ``(coef, i, j)``: ``coef(t) -> (c, c_dot, c_ddot)`` (or a float),
        ``i, j`` vector indices; ``s`` None or ``s(t) -> (s, s_dot, s_ddot)``.
    names : list of str, one per row
    """

    #: B of ``linear_rows`` may change with time (frames move)
    constant_B = False

    def __init__(self, vectors, rows, names, name="joint", role=None):
        self.name = name
        self.role = role
        cols = sorted({int(c) for vec in vectors for _, (cs, _, _) in vec for c in cs})
        self.cols = np.array(cols, int)
        pos = {c: i for i, c in enumerate(cols)}
        nloc = len(cols)
        self._X, self._f = [], []
        for vec in vectors:
            X = np.zeros((3, nloc))
            fs = []
            for sign, (cs, Xp, f) in vec:
                for k, c in enumerate(cs):
                    X[:, pos[int(c)]] += sign * Xp[:, k]
                if f is not None:
                    fs.append((sign, f))
            self._X.append(X)
            self._f.append(fs)
        self._rows = [([(c if callable(c) else constant(float(c)), i, j) for c, i, j in terms], s)
                      for terms, s in rows]
        self.m = len(rows)
        self.names = [f"{name}.{n}" for n in names]
        self.linear = all(not (np.any(self._X[i]) and np.any(self._X[j]))
                          for terms, _ in self._rows for _, i, j in terms)
        self._hess_blocks = [[(c, self._X[i].T @ self._X[j] + self._X[j].T @ self._X[i])
                              for c, i, j in terms] for terms, _ in self._rows]
        self._cache_t = None

    def _offsets(self, t):
        if t == self._cache_t:
            return self._cache
        out = []
        for fs in self._f:
            f0, f1, f2 = np.zeros(3), np.zeros(3), np.zeros(3)
            for sign, f in fs:
                a, b, c = f(t)
                f0, f1, f2 = f0 + sign * a, f1 + sign * b, f2 + sign * c
            out.append((f0, f1, f2))
        coefs = [[c(t) for c, _, _ in terms] for terms, _ in self._rows]
        svals = [s(t) if s is not None else (0.0, 0.0, 0.0) for _, s in self._rows]
        self._cache_t, self._cache = t, (out, coefs, svals)
        return self._cache

    def _vectors(self, ql, t):
        off, coefs, svals = self._offsets(t)
        return [X @ ql + o[0] for X, o in zip(self._X, off)], off, coefs, svals

    def phi(self, q, t):
        """Row values."""
        x, _, coefs, svals = self._vectors(q[self.cols], t)
        return np.array([sum(c[0] * (x[i] @ x[j]) for c, (_, i, j) in zip(cr, terms)) + s[0]
                         for (terms, _), cr, s in zip(self._rows, coefs, svals)])

    def jac(self, q, t):
        """d phi / d q[cols], shape (m, len(cols))."""
        x, _, coefs, _ = self._vectors(q[self.cols], t)
        J = np.zeros((self.m, len(self.cols)))
        for r, ((terms, _), cr) in enumerate(zip(self._rows, coefs)):
            for c, (_, i, j) in zip(cr, terms):
                J[r] += c[0] * (x[j] @ self._X[i] + x[i] @ self._X[j])
        return J

    def hess(self, q, t, lam):
        """d(phi_q^T lam)/dq on cols, or None when linear."""
        if self.linear:
            return None
        _, coefs = self._offsets(t)[:2]
        H = np.zeros((len(self.cols), len(self.cols)))
        for r, (blocks, cr) in enumerate(zip(self._hess_blocks, coefs)):
            for (_, Hb), c in zip(blocks, cr):
                H += lam[r] * c[0] * Hb
        return H

    def gamma(self, q, v, t):
        """Acceleration right-hand side ``-(phi_q v)_q v - 2 phi_qt v - phi_tt``."""
        ql, vl = q[self.cols], v[self.cols]
        x, off, coefs, svals = self._vectors(ql, t)
        xd = [X @ vl + o[1] for X, o in zip(self._X, off)]
        fdd = [o[2] for o in off]
        out = np.zeros(self.m)
        for r, ((terms, _), cr, s) in enumerate(zip(self._rows, coefs, svals)):
            val = s[2]
            for (c, cd, cdd), (_, i, j) in zip(cr, terms):
                val += (cdd * (x[i] @ x[j]) + 2 * cd * (xd[i] @ x[j] + x[i] @ xd[j])
                        + c * (fdd[i] @ x[j] + 2 * (xd[i] @ xd[j]) + x[i] @ fdd[j]))
            out[r] = -val
        return out

    def linear_rows(self, t):
        """``(B, g)`` with ``phi = B q[cols] - g`` (only when ``linear``)."""
        off, coefs, svals = self._offsets(t)
        B = np.zeros((self.m, len(self.cols)))
        g = np.zeros(self.m)
        for r, ((terms, _), cr, s) in enumerate(zip(self._rows, coefs, svals)):
            g[r] = -s[0]
            for c, (_, i, j) in zip(cr, terms):
                fi, fj = off[i][0], off[j][0]
                B[r] += c[0] * (fj @ self._X[i] + fi @ self._X[j])
                g[r] -= c[0] * (fi @ fj)
        return B, g


_E = np.eye(3)


def unit_vectors():
    """The world axes as constant vectors (rows of a spherical joint dot them)."""
    return [[(1.0, (np.zeros(0, int), np.zeros((3, 0)), constant_vector(_E[k])))] for k in range(3)]


def constant_vector(e):
    """A vector ``f(t) = e`` with zero derivatives."""
    z = np.zeros(3)
    return lambda t: (e, z, z)


def spherical_rows(a_point, b_point):
    """Vectors and rows making two points coincide (3 rows)."""
    vectors = unit_vectors() + [[(1.0, a_point), (-1.0, b_point)]]
    rows = [([(1.0, k, 3)], None) for k in range(3)]
    return vectors, rows, ["x", "y", "z"]


