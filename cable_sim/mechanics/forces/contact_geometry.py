"""Signed distance of points to primitive shapes, its gradient and Hessian (numpy reference).

Every shape is in its own frame (the axis of capsules and cylinders is z): ``kind`` 0 sphere
(``radius``), 1 capsule (``radius``, half length ``h``: a segment from -h to h along z
swept by the radius), 2 cylinder (``radius``, half length ``h``, flat caps), 3 box (half
edge lengths ``a``).  For points ``x`` (P, 3) the distance ``d`` to the surface (negative
inside), the outward normal ``n = grad d`` and ``G = d n / d x`` (the Hessian of d: the
surface's curvature seen from the point) are exact on every face, edge and corner of the
sphere, capsule and box and on the cylinder's mantle and caps; at a cylinder's rim the
closest point on the rim circle is used and G leaves out the circle's own curvature
(a relative error of d / radius there).  ``_contact_numba.py`` has the same in loops.
"""

import numpy as np

SPHERE, CAPSULE, CYLINDER, BOX = 0, 1, 2, 3
KINDS = {"sphere": SPHERE, "capsule": CAPSULE, "cylinder": CYLINDER, "box": BOX}
_I = np.eye(3)


def _point(u):
    """Distance, normal and Hessian of |u| (distance to a point), u (P, 3)."""
    r = np.linalg.norm(u, axis=1)
    r = np.where(r > 1e-15, r, 1e-15)
    n = u / r[:, None]
    G = (_I - n[:, :, None] * n[:, None, :]) / r[:, None, None]
    return r, n, G


def distance(kind, params, x):
    """``(d, n, G)`` of points ``x`` (P, 3) to one shape in its frame (module docstring).

    ``params`` = (radius, h, a_x, a_y, a_z): what the kind needs.
    """
    R, h = params[0], params[1]
    x = np.asarray(x, float)
    if kind == SPHERE:
        r, n, G = _point(x)
        return r - R, n, G
    if kind == CAPSULE:
        zc = np.clip(x[:, 2], -h, h)
        u = x.copy()
        u[:, 2] -= zc
        r, n, G = _point(u)
        inner = np.abs(x[:, 2]) < h
        ez = np.zeros((1, 3, 3))
        ez[0, 2, 2] = 1.0
        G = np.where(inner[:, None, None], G - ez / r[:, None, None], G)
        return r - R, n, G
    if kind == CYLINDER:
        rho = np.hypot(x[:, 0], x[:, 1])
        rho = np.where(rho > 1e-15, rho, 1e-15)
        er = np.stack([x[:, 0] / rho, x[:, 1] / rho, np.zeros(len(x))], 1)
        ez = np.stack([np.zeros(len(x)), np.zeros(len(x)), np.sign(x[:, 2]) + (x[:, 2] == 0)], 1)
        dr, dz = rho - R, np.abs(x[:, 2]) - h
        Gr = (_I - np.diag([0.0, 0.0, 1.0]) - er[:, :, None] * er[:, None, :]) / rho[:, None, None]
        # mantle, cap, rim (outside both), inside (the nearer face)
        rim_u = x - (R * er + h * ez)
        rr, rn, rG = _point(rim_u)
        radial = (dr >= dz)
        d = np.where(radial, dr, dz)
        n = np.where(radial[:, None], er, ez)
        G = np.where(radial[:, None, None], Gr, 0.0)
        rim = (dr > 0) & (dz > 0)
        d = np.where(rim, rr, d)
        n = np.where(rim[:, None], rn, n)
        G = np.where(rim[:, None, None], rG, G)
        return d, n, G
    if kind == BOX:
        a = np.asarray(params[2:5], float)
        c = np.clip(x, -a, a)
        u = x - c
        outside = np.any(np.abs(x) > a, axis=1)
        r, n, _ = _point(u)
        D = (np.abs(x) > a).astype(float)
        G = (D[:, :, None] * _I[None] - n[:, :, None] * n[:, None, :]) / r[:, None, None]
        # inside: the nearest face
        gap = np.abs(x) - a
        k = np.argmax(gap, axis=1)
        di = gap[np.arange(len(x)), k]
        ni = np.zeros_like(x)
        ni[np.arange(len(x)), k] = np.sign(x[np.arange(len(x)), k]) + (x[np.arange(len(x)), k] == 0)
        d = np.where(outside, r, di)
        n = np.where(outside[:, None], n, ni)
        G = np.where(outside[:, None, None], G, 0.0)
        return d, n, G
    raise ValueError(f"unknown shape kind {kind}")


def penalty(d, n, G, w, omega, radius, k, c, mu, eps):
    """Penalty contact force on points (P, 3) and its Jacobians, world frame.

    ``d, n, G`` the distance data (world), ``w`` (P, 3) the points' velocities relative to
    the shape's material point there, ``omega`` (3,) the shape's angular velocity,
    ``radius`` the cable's, ``k, c`` (P,) the points' penalty stiffness and damping (N/m,
    N s/m), ``mu`` the friction coefficient, ``eps`` the regularising slip speed.

    Returns ``f`` (P, 3), ``Kx = -df/dx`` (P, 3, 3), ``Cv = -df/dv`` (P, 3, 3), the
    penetration ``g = radius - d`` (P,).  Normal force ``N = k g - c (n . w)`` where
    ``g > 0`` (clipped at 0), friction ``-mu N v_t / sqrt(|v_t|^2 + eps^2)``.
    """
    g = radius - d
    W = np.array([[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]],
                  [-omega[1], omega[0], 0.0]])
    nw = np.einsum("pa,pa->p", n, w)
    N = k * g - c * nw
    on = (g > 0) & (N > 0)
    N = np.where(on, N, 0.0)
    wG = np.einsum("pa,pab->pb", w, G)
    nW = n @ W
    # dN/dx and dN/dv (rows)
    dNdx = -k[:, None] * n - c[:, None] * (wG - nW)
    dNdv = -c[:, None] * n
    dNdx = np.where(on[:, None], dNdx, 0.0)
    dNdv = np.where(on[:, None], dNdv, 0.0)
    f = N[:, None] * n
    dfdx = n[:, :, None] * dNdx[:, None, :] + N[:, None, None] * G
    dfdv = n[:, :, None] * dNdv[:, None, :]
    if mu > 0:
        vt = w - nw[:, None] * n
        s = np.sqrt(np.einsum("pa,pa->p", vt, vt) + eps * eps)
        Pn = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
        # dvt/dx and dvt/dv
        dvtdx = -(Pn @ W) - nw[:, None, None] * G - n[:, :, None] * wG[:, None, :]
        dvtdv = Pn
        S = np.eye(3)[None] / s[:, None, None] - vt[:, :, None] * vt[:, None, :] / s[:, None, None] ** 3
        ft = -mu * N[:, None] * vt / s[:, None]
        f = f + ft
        dfdx = dfdx - mu * (vt[:, :, None] * dNdx[:, None, :] / s[:, None, None]
                            + N[:, None, None] * (S @ dvtdx))
        dfdv = dfdv - mu * (vt[:, :, None] * dNdv[:, None, :] / s[:, None, None]
                            + N[:, None, None] * (S @ dvtdv))
    on3 = on[:, None, None]
    return (np.where(on[:, None], f, 0.0), np.where(on3, -dfdx, 0.0),
            np.where(on3, -dfdv, 0.0), g)
