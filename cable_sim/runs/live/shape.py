"""Material points of the cable the live simulation evaluates: as arrays for the element's
strain operator, and the top surface along the centre line (for drawing)."""

import numpy as np

from cable_sim.mechanics.strain import Point

__all__ = ["centreline_points", "point_arrays"]


def point_arrays(points):
    """``(element, xi, y, z)`` arrays of points, as ``strain_operator`` takes them."""
    return (np.array([p.element for p in points], int), np.array([p.xi for p in points]),
            np.array([p.y for p in points]), np.array([p.z for p in points]))


def centreline_points(cab, k, per_element):
    """Top-surface points (z = +h/2) at the centre line's ``k`` points."""
    h = 2.0 * cab.element.section.extent_z
    out = []
    for shape_start, shape in zip(np.cumsum([0] + [s.elements for s in cab.shapes]),
                                  cab.shapes):
        for e in range(shape.elements):
            for i in range(per_element):
                out.append(Point("c", shape_start + e, i / per_element, 0.0, 0.5 * h))
        out.append(Point("c", shape_start + shape.elements - 1, 1.0, 0.0, 0.5 * h))
    return out[:k]
