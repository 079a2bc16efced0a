"""Material points of the cable the live simulation evaluates: as arrays for the element's
strain operator, and the top surface along the centre line (for drawing)."""

import numpy as np

from cable_sim.mechanics.strain import Point, stress_from_strain

__all__ = ["centreline_points", "point_arrays", "snapshot"]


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


def snapshot(sim, state, shape_strain, points, per_element):
    """The state for drawing: centre line (k, 3) with its top-surface strain and stress
    (k,), the points of interest (P, 3), the robot's link segments (L, 2, 3), all world
    frame, m; the link and point names and the cable's thickness (m).

    ``shape_strain`` is the element's strain operator at the centre line's top surface.
    """
    cab = sim.cable
    q = state.q
    el = cab.element
    X = el.element_vectors(q[: cab.n])
    eps = shape_strain(X)
    S = stress_from_strain(eps, el.material)
    e, xi, y, z = point_arrays(points)
    return {"shape": cab.centerline(q[: cab.n], per_element),
            "shape_strain": eps[:, 0, 0].copy(), "shape_stress": S[:, 0, 0].copy(),
            "poi_xyz": el.positions_at(X, e, xi, y, z),
            "links": sim.robot.link_segments(q, state.t),
            "link_names": list(sim.robot.robot.order),
            "point_names": [p.name for p in points],
            "thickness": 2.0 * el.section.extent_z}
