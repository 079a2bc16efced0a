"""Clips: a cable's material point at a given arc length held by a link (or the ground).

The held point and its field vectors are linear in the coordinates (``routing.ElementMaps``),
so every mode is rows of dot products (``DotConstraint``) with the hold frame's axes
``t, w, h`` (tangent, width, height; columns of ``R_local`` in the anchor's axes):

* ``pinned``: the point is at the hold (3 rows);
* ``swivel``: and its tangent is along ``t`` (free to turn about it): ``w . r_x = h . r_x = 0``
  (elements with ``r_x``), or the section normal to ``t``: ``t . r_y = t . r_z = 0``
  (ancf3333, which carries no ``r_x``);
* ``fixed``: and its section keeps its orientation (Haug's dot-1 set, as the paper's bracket):
  ``t . r_y = t . r_z = w . r_z = 0``; for an element without section vectors (ancf_cable, no
  twist) this is the swivel's rows.

Reactions (``reaction``): the force the clip applies to the cable is ``-lam`` of the position
rows; a row ``u . v = 0`` with ``u`` fixed in the anchor applies the torque ``lam (u x v)``
(its virtual work under a rotation ``dtheta`` of the cable section, ``dv = dtheta x v``).
"""

import numpy as np

from cable_sim.mechanics.constraints.dot import DotConstraint, Role, spherical_rows
from cable_sim.mechanics.frames import cross

CLIP_MODES = ("fixed", "pinned", "swivel")


def direction_pairs(cable, mode):
    """``(axis index of R_local, field vector)`` of the orientation rows of a mode."""
    if mode == "pinned":
        return []
    if cable.has_vector("r_y"):
        pairs = [(0, "r_y"), (0, "r_z")]
        return pairs + [(1, "r_z")] if mode == "fixed" else pairs
    return [(1, "r_x"), (2, "r_x")]


class ClipConstraint(DotConstraint):
    """A clip holding the cable point ``(element, xi)`` at ``c_local`` of ``anchor`` with the
    hold frame ``R_local`` (anchor axes), in one of ``CLIP_MODES``.

    Parameters
    ----------
    anchor : cable_sim.mechanics.constraints.dot.Anchor
        A prescribed frame or a natural-coordinate body.
    maps : cable_sim.mechanics.routing.ElementMaps
    element, xi : int, float
        The held material point.
    c_local, R_local : (3,), (3, 3)
        Hold position and frame (columns t, w, h) in the anchor's axes.
    """

    def __init__(self, anchor, maps, element, xi, c_local, R_local, mode, name, link=None,
                 node=None):
        if mode not in CLIP_MODES:
            raise ValueError(f"clip {name!r}: mode {mode!r} is not one of {CLIP_MODES}")
        self.anchor, self.element_index, self.xi = anchor, element, xi
        self.point_local = np.asarray(c_local, float)
        self.R_local = np.asarray(R_local, float)
        self.mode = mode
        cols = maps.cols(element)

        def field(vector):
            return cols, maps.matrix(maps.weights(element, xi, vector)), None
        vectors, rows, names = spherical_rows(field("r"), anchor.point(self.point_local))
        self.pairs = direction_pairs(maps.cable, mode)
        self._row_vectors = []
        for axis, vec in self.pairs:
            vectors += [[(1.0, anchor.direction(self.R_local[:, axis]))], [(1.0, field(vec))]]
            rows.append(([(1.0, len(vectors) - 2, len(vectors) - 1)], None))
            names.append(f"{'twh'[axis]}.{vec}")
            self._row_vectors.append(len(vectors) - 1)
        super().__init__(vectors, rows, names, name, Role("clip", link=link, node=node))

    def anchor_point(self, q, t):
        """The hold's world position at ``(q, t)``."""
        return self.anchor.position(q, t, self.point_local)

    def hold_rotation(self, q, t):
        """The hold frame (columns t, w, h) in the world at ``(q, t)``."""
        return self.anchor.rotation(q, t) @ self.R_local

    def reaction(self, q, t, lam):
        """Force and torque (about the held point) the clip applies to the cable, world."""
        F = -np.asarray(lam[:3], float)
        tau = np.zeros(3)
        if self.pairs:
            x = self._vectors(q[self.cols], t)[0]
            R = self.hold_rotation(q, t)
            for r, ((axis, _), iv) in enumerate(zip(self.pairs, self._row_vectors)):
                tau += lam[3 + r] * cross(R[:, axis], x[iv])
        return F, tau


def clip_at(anchor, cable, maps, chain, s, c_local, R_local, mode, name, link=None):
    """A ``ClipConstraint`` at arc length ``s`` of a chain (``role.node`` set when the point is
    a chain end, where the element's strain recovery uses the reaction)."""
    e, xi = cable.locate(chain, s)
    node = None
    first, count = cable.chains[chain]
    conn = cable.connectivity[e]
    if xi == 0.0 and conn[0] == first:
        node = cable.coords_per_node * int(conn[0])
    elif xi == 1.0 and conn[-1] == first + count - 1:
        node = cable.coords_per_node * int(conn[-1])
    return ClipConstraint(anchor, maps, e, xi, c_local, R_local, mode, name, link, node)
