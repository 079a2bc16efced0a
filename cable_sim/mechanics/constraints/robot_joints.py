"""Robot joints and rigid bodies as dot-product constraints (natural coordinates).

A rigid body's 12 natural coordinates need 6 orthonormality rows (``body_frame``); a joint
between a parent anchor (a prescribed frame or a body) and a child body is a spherical joint
plus axis rows, and an optional driving row (``link_joint``).
"""

import math

import numpy as np

from cable_sim.mechanics.constraints.dot import (DotConstraint, Role, constant, perpendiculars,
                                                 spherical_rows, unit_vectors)


def body_frame(body_offset, name="body"):
    """Orthonormality of a natural-coordinate body's axes (6 rows)."""
    cols = body_offset + np.arange(12)
    vecs = []
    for k in range(3):
        X = np.zeros((3, 12))
        X[:, 3 + 3 * k: 6 + 3 * k] = np.eye(3)
        vecs.append([(1.0, (cols, X, None))])
    rows = [([(1.0, 0, 0)], constant(-1.0)), ([(1.0, 1, 1)], constant(-1.0)),
            ([(1.0, 2, 2)], constant(-1.0)), ([(1.0, 0, 1)], None), ([(1.0, 1, 2)], None),
            ([(1.0, 2, 0)], None)]
    return DotConstraint(vecs, rows, ["uu", "vv", "ww", "uv", "vw", "wu"], name, Role("body"))


def link_joint(parent, child, joint_type, origin, R_joint, axis, drive=None, name="joint"):
    """A robot joint between a parent anchor and a child body (natural coordinates).

    ``origin`` and ``R_joint`` place the joint frame in the parent link frame; the child
    link frame coincides with the joint frame at zero joint position; ``axis`` is in the
    joint frame.  ``drive(t) -> (x, x_dot, x_ddot)`` adds the driving constraint (rad or m)
    as the last row: for revolute joints ``cos(x) (b . d) - sin(x) (b . c) = 0``, whose
    multiplier is minus the joint torque; for prismatic ``(p_c - p_p) . a - x = 0``.
    """
    axis = np.asarray(axis, float)
    n1, n2 = perpendiculars(axis)
    a_p = R_joint @ axis                   # joint axis in parent link axes
    c_p, d_p = R_joint @ n1, R_joint @ n2  # perpendiculars in parent link axes
    vectors, rows, names = spherical_rows(child.point(np.zeros(3)), parent.point(origin))
    if joint_type == "prismatic":
        vectors = unit_vectors() + [[(1.0, child.point(np.zeros(3))), (-1.0, parent.point(origin))]]
        rows, names = [], []
    vectors += [[(1.0, child.direction(axis))], [(1.0, child.direction(n1))],
                [(1.0, parent.direction(a_p))], [(1.0, parent.direction(c_p))],
                [(1.0, parent.direction(d_p))]]
    ax_c, n1_c, ax_p, c_par, d_par = 4, 5, 6, 7, 8
    if joint_type in ("revolute", "continuous"):
        rows += [([(1.0, ax_c, c_par)], None), ([(1.0, ax_c, d_par)], None)]
        names += ["axis.c", "axis.d"]
        if drive is not None:
            def cosx(t):
                x, xd, xdd = drive(t)
                return math.cos(x), -math.sin(x) * xd, -math.cos(x) * xd**2 - math.sin(x) * xdd
            def msinx(t):
                x, xd, xdd = drive(t)
                return (-math.sin(x), -math.cos(x) * xd,
                        math.sin(x) * xd**2 - math.cos(x) * xdd)
            rows.append(([(cosx, n1_c, d_par), (msinx, n1_c, c_par)], None))
            names.append("drive")
    elif joint_type == "prismatic":
        rows += [([(1.0, ax_c, c_par)], None), ([(1.0, ax_c, d_par)], None),
                 ([(1.0, 3, c_par)], None), ([(1.0, 3, d_par)], None),
                 ([(1.0, n1_c, d_par)], None)]
        names += ["axis.c", "axis.d", "line.c", "line.d", "twist"]
        if drive is not None:
            rows.append(([(1.0, 3, ax_p)], lambda t: tuple(-x for x in drive(t))))
            names.append("drive")
    elif joint_type == "fixed":
        rows += [([(1.0, ax_c, c_par)], None), ([(1.0, ax_c, d_par)], None),
                 ([(1.0, n1_c, d_par)], None)]
        names += ["axis.c", "axis.d", "twist"]
    else:
        raise ValueError(f"joint {name!r}: unsupported type {joint_type!r}")
    return DotConstraint(vectors, rows, names, name,
                         Role("joint", child=child, drive=drive is not None))
