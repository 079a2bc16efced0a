"""Clamps: a cable node's nodal vectors held to a frame (fixed or moving).

The targets keep the node's installed pose in the frame's axes: position ``c`` and the
nodal direction vectors ``g`` are stored in the frame, so ``phi = B q[cols] - g(t)`` is
linear in q.
"""

import numpy as np

from cable_sim.mechanics.constraints.dot import Role, perpendiculars
from cable_sim.mechanics.frames import cross, skew

#: ``full``: every nodal vector (for nodes of (r, r_x) only: as ``position_axis``);
#: ``position``: r; ``position_axis``: r and the direction of r_x (r_x free to stretch
#: along it; needs an element whose nodes carry r_x).
CLAMP_MODES = ("full", "position", "position_axis")


class NodeClamp:
    """Clamp a cable node to a frame, keeping its installed pose.

    Parameters
    ----------
    offset : int
        Global index of the node's first coordinate.
    vectors : tuple of str
        The node's nodal vectors in order (the element's ``vectors``; ``r`` first).
    q_node : ndarray, shape (3 * len(vectors),)
        The node's coordinates when clamped (world frame); kept in the frame's axes.
    frame : object with ``state(t)`` and ``pose(t)`` (``cable_sim.mechanics.frames``)
    t0 : float
        Time at which ``q_node`` and the frame pose correspond.
    mode : {"full", "position", "position_axis"}
    role : Role
    """

    linear = True

    def __init__(self, offset, vectors, q_node, frame, t0=0.0, mode="full", name="clamp",
                 role=None):
        if mode not in CLAMP_MODES:
            raise ValueError(f"clamp mode {mode!r} is not one of {CLAMP_MODES}")
        if mode == "full" and tuple(vectors) == ("r", "r_x"):
            # a gradient-deficient cable's |r_x| is its axial strain there: holding it would
            # force zero axial strain at the clamp, an O(h) error in the whole first
            # element's stretch (measured on the paper scene: the clamp strain then
            # converges as h, and misses the axial part, -0.22 % of 4.4 %, for good)
            mode = "position_axis"
        if mode == "position_axis" and "r_x" not in vectors:
            raise ValueError(f"clamp mode 'position_axis' holds r_x, which nodes of this "
                             f"element ({', '.join(vectors)}) do not carry")
        self.frame, self.mode, self.name = frame, mode, name
        self.role = role or Role("clamp", node=offset)
        nv = len(vectors)
        st = frame.state(t0)
        v = np.asarray(q_node, float).reshape(nv, 3)
        self.c = st.R.T @ (v[0] - st.p)         # node position in the frame's axes
        self.g = (st.R.T @ v[1:].T).T            # direction vectors in the frame's axes
        comp = ["x", "y", "z"]
        if mode == "full":
            self.cols = offset + np.arange(3 * nv)
            self.names = [f"{name}.{vec}.{c}" for vec in vectors for c in comp]
        elif mode == "position":
            self.cols = offset + np.arange(3)
            self.names = [f"{name}.r.{c}" for c in comp]
        else:
            ix = vectors.index("r_x")
            self.cols = np.concatenate([offset + np.arange(3), offset + 3 * ix + np.arange(3)])
            self.perp = np.array(perpendiculars(self.g[ix - 1]))  # (2, 3), frame axes
            self.names = [f"{name}.r.{c}" for c in comp] + [f"{name}.axis_1", f"{name}.axis_2"]
        self.m = len(self.names)
        self._local = np.vstack([self.c, self.g])
        self._rows_t, self._rows = None, None
        self._jac_const = None if mode == "position_axis" else np.eye(self.m)

    def _targets(self, st):
        """Target nodal vectors and their second time derivatives, (nv, 3) each."""
        world = self._local @ st.R.T
        # Rigid-body acceleration of fixed vectors: (alpha x + w x w x) as one 3x3 matrix.
        W = skew(st.w)
        acc = world @ (skew(st.alpha) + W @ W).T
        tgt = world.copy()
        tgt[0] += st.p
        acc[0] += st.a
        return tgt, acc

    @property
    def constant_B(self):
        """B does not depend on time (all modes but position_axis)."""
        return self.mode != "position_axis"

    def linear_rows(self, t):
        """``(B, g)`` with ``phi = B q[cols] - g``; B is (m, len(cols))."""
        if t == self._rows_t:
            return self._rows
        p, R = self._pose(t)
        tgt = self._local @ R.T
        tgt[0] += p
        if self.mode != "position_axis":
            rows = (self._jac_const, tgt.reshape(-1)[: self.m])
        else:
            B = np.zeros((5, 6))
            B[:3, :3] = np.eye(3)
            B[3:, 3:] = self.perp @ R.T
            rows = (B, np.concatenate([tgt[0], np.zeros(2)]))
        self._rows_t, self._rows = t, rows
        return rows

    def _pose(self, t):
        return self.frame.pose(t)

    def phi(self, q, t):
        """Constraint violation, m for positions (dimensionless for gradients)."""
        B, g = self.linear_rows(t)
        return B @ q[self.cols] - g

    def jac(self, q, t):
        """d phi / d q[cols]."""
        return self.linear_rows(t)[0]

    def gamma(self, q, v, t):
        """Acceleration right-hand side (Eq. 11)."""
        st = self.frame.state(t)
        _, acc = self._targets(st)
        if self.mode != "position_axis":
            return acc.reshape(-1)[: self.m]
        n = self.perp @ st.R.T                      # (2, 3) world
        ndot = cross(st.w, n)
        nddot = cross(st.alpha, n) + cross(st.w, ndot)
        rx, vx = q[self.cols[3:6]], v[self.cols[3:6]]
        return np.concatenate([acc[0], -(nddot @ rx) - 2.0 * (ndot @ vx)])

    def hess(self, q, t, lam):
        """Linear in q: no second-derivative term."""
        return None
