"""The paper's bracket joint (Eq. 9) between a body or frame and a cable node.

A spherical joint (node position = anchor point) plus dot products between axes fixed in
the anchor and the node's direction vectors, so the node keeps its installed orientation
relative to the anchor:

* elements that carry the section (``r_y``, ``r_z``): ``u1 . r_y = u1 . r_z = u2 . r_z = 0``
  with ``u1`` normal to the installed section plane and ``u2`` perpendicular to ``u1`` and
  ``r_z``: 6 degrees of freedom removed.  Eq. 9 as printed has ``v2^i . v1^j`` as its third
  row; with ``v1^i`` along the node's tangent that row is implied by the first two and
  leaves the twist about the cable axis free, so the rows are Haug's (1989, the paper's
  ref. [7]) dot-1 set for parallel frames, which lock it;
* elements without a section (``ancf_cable``): ``u1 . r_x = u2 . r_x = 0`` with ``u1, u2``
  perpendicular to the installed tangent: position and tangent held (5 degrees of freedom;
  the twist is not a coordinate of such a cable).
"""

import numpy as np

from cable_sim.mechanics.constraints.dot import (Anchor, DotConstraint, Role, perpendiculars,
                                                 spherical_rows)
from cable_sim.mechanics.frames import cross


def bracket(anchor, cable, node_offset, q0, t0=0.0, name="bracket", link=None):
    """A bracket joint of the cable node at ``node_offset`` to ``anchor`` (frame or body),
    installed at the coordinates ``q0`` at time ``t0``."""
    node = Anchor.of_node(cable, node_offset, name)
    R = anchor.rotation(q0, t0)
    c_local = R.T @ (q0[node_offset: node_offset + 3] - anchor.position(q0, t0))
    if cable.has_vector("r_y") and cable.has_vector("r_z"):
        ry = q0[node.vectors["r_y"]: node.vectors["r_y"] + 3]
        rz = q0[node.vectors["r_z"]: node.vectors["r_z"] + 3]
        u1 = cross(ry, rz)
        u1 /= np.linalg.norm(u1)
        u2 = cross(rz, u1)
        u2 /= np.linalg.norm(u2)
        pairs = [(u1, "r_y"), (u1, "r_z"), (u2, "r_z")]
    else:
        rx = q0[node.vectors["r_x"]: node.vectors["r_x"] + 3]
        u1, u2 = perpendiculars(rx)
        pairs = [(u1, "r_x"), (u2, "r_x")]
    axes = {id(u): R.T @ u for u, _ in pairs}
    cls = FrameBracket if anchor.kind == "frame" else Bracket
    return cls(anchor, node, c_local, [(axes[id(u)], vec) for u, vec in pairs], name,
               Role("bracket", link=link, node=node_offset))


class Bracket(DotConstraint):
    """Bracket rows (see the module docstring) as a ``DotConstraint``.

    ``pairs``: ``(u_local, vector name)``: the anchor axis ``u`` (anchor axes) dotted with
    the node's nodal vector.
    """

    def __init__(self, anchor, node, c_local, pairs, name, role):
        self.anchor, self.node_offset, self.point_local = anchor, node.offset, c_local
        vectors, rows, names = spherical_rows(node.point(None), anchor.point(c_local))
        self.pairs = pairs
        for u, vec in pairs:
            vectors += [[(1.0, anchor.direction(u))], [(1.0, node.direction(vec))]]
            rows.append(([(1.0, len(vectors) - 2, len(vectors) - 1)], None))
            names.append(f"u.{vec}")
        self._node_vectors = node.vectors
        super().__init__(vectors, rows, names, name, role)


class FrameBracket(Bracket):
    """A bracket on a prescribed frame: its linear rows written out (the live hot path),
    ``r - (p + R c) = 0`` and ``(R u) . v = 0``; equal to the generic rows (tested)."""

    def __init__(self, anchor, node, c_local, pairs, name, role):
        super().__init__(anchor, node, c_local, pairs, name, role)
        pos = {int(c): i for i, c in enumerate(self.cols)}
        off = self.node_offset
        self._ir = [pos[off + a] for a in range(3)]
        self._iv = [[pos[self._node_vectors[vec] + a] for a in range(3)] for _, vec in pairs]
        self._B = np.zeros((self.m, len(self.cols)))
        self._B[[0, 1, 2], self._ir] = 1.0
        self._rows_t, self._rows_cache = None, None

    def linear_rows(self, t):
        """``(B, g)`` with ``phi = B q[cols] - g``."""
        if t == self._rows_t:
            return self._rows_cache
        st = self.anchor.frame.state(t)
        B = self._B.copy()
        for r, ((u, _), iv) in enumerate(zip(self.pairs, self._iv)):
            B[3 + r, iv] = st.R @ u
        g = np.zeros(self.m)
        g[:3] = st.p + st.R @ self.point_local
        self._rows_t, self._rows_cache = t, (B, g)
        return B, g


class NodeTie:
    """Two cable nodes held together: equal positions and equal tangents ``r_x`` (6 linear
    rows), for joining chains of an element without section vectors."""

    linear = True
    constant_B = True

    def __init__(self, cols_a, cols_b, name):
        self.name, self.role = name, Role("junction")
        self.cols = np.concatenate([cols_a, cols_b])
        self.m = len(cols_a)
        self._B = np.hstack([np.eye(self.m), -np.eye(self.m)])
        self._g = np.zeros(self.m)
        self.names = [f"{name}.{v}.{c}" for v in ("r", "r_x") for c in "xyz"]

    def linear_rows(self, t):
        """``(B, g)`` with ``phi = B q[cols] - g``."""
        return self._B, self._g

    def phi(self, q, t):
        """Position and tangent gaps."""
        return self._B @ q[self.cols]

    def jac(self, q, t):
        """d phi / d q[cols] (constant)."""
        return self._B

    def gamma(self, q, v, t):
        """Linear and time-independent: zero."""
        return self._g

    def hess(self, q, t, lam):
        """Linear in q."""
        return None


def node_tie(cable, off_a, off_b, name):
    """A ``NodeTie`` of the nodes at coordinate offsets ``off_a`` and ``off_b``."""
    def cols(off):
        return np.concatenate([off + np.arange(3),
                               cable.vector_offset(off, "r_x") + np.arange(3)])
    return NodeTie(cols(off_a), cols(off_b), name)
