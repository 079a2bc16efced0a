"""Compiled penalty contact: ``contact_geometry.distance`` and ``penalty`` in loops over
points and shapes (tested equal to the numpy reference).

``shapes`` (S, 24) rows: kind, radius, h, a_x, a_y, a_z, origin p (3), rotation R (9, row
major), the shape's velocity at its origin (3) and angular velocity (3); world frame.
"""

import math

import numpy as np

from cable_sim.mechanics.jit import njit


@njit
def _local(kind, R_, h, ax, ay, az, q):
    """Distance, normal, Hessian of a local point q (3,) to a shape in its frame."""
    n = np.zeros(3)
    G = np.zeros((3, 3))
    u = q.copy()
    pointlike = True
    drop_z = False
    if kind == 0:
        pass
    elif kind == 1:
        zc = min(max(q[2], -h), h)
        u[2] = q[2] - zc
        drop_z = abs(q[2]) < h
    elif kind == 2:
        rho = math.sqrt(q[0] * q[0] + q[1] * q[1])
        rho = max(rho, 1e-15)
        er0, er1 = q[0] / rho, q[1] / rho
        sz = 1.0 if q[2] >= 0 else -1.0
        dr, dz = rho - R_, abs(q[2]) - h
        if dr > 0 and dz > 0:
            u[0] = q[0] - R_ * er0
            u[1] = q[1] - R_ * er1
            u[2] = q[2] - h * sz
        elif dr >= dz:
            n[0], n[1] = er0, er1
            for i in range(3):
                for j in range(3):
                    G[i, j] = ((1.0 if i == j else 0.0) - (1.0 if (i == 2 and j == 2) else 0.0)
                               - n[i] * n[j]) / rho
            return dr, n, G
        else:
            n[2] = sz
            return dz, n, G
        R_ = 0.0
    else:
        a = np.array([ax, ay, az])
        outside = False
        D = np.zeros(3)
        for i in range(3):
            if abs(q[i]) > a[i]:
                outside = True
                D[i] = 1.0
                u[i] = q[i] - (a[i] if q[i] > 0 else -a[i])
            else:
                u[i] = 0.0
        if not outside:
            k = 0
            best = abs(q[0]) - a[0]
            for i in range(1, 3):
                if abs(q[i]) - a[i] > best:
                    best, k = abs(q[i]) - a[i], i
            n[k] = 1.0 if q[k] >= 0 else -1.0
            return best, n, G
        r = max(math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), 1e-15)
        for i in range(3):
            n[i] = u[i] / r
        for i in range(3):
            for j in range(3):
                G[i, j] = ((D[i] if i == j else 0.0) - n[i] * n[j]) / r
        return r, n, G
    if pointlike:
        r = max(math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), 1e-15)
        for i in range(3):
            n[i] = u[i] / r
        for i in range(3):
            for j in range(3):
                G[i, j] = ((1.0 if i == j else 0.0) - n[i] * n[j]
                           - (1.0 if (drop_z and i == 2 and j == 2) else 0.0)) / r
        return r - R_, n, G
    return 0.0, n, G


@njit
def contact_points(x, v, shapes, radius, k, c, mu, eps, f, Kx, Cv, gap, shape_force):
    """Penalty forces on points x (P, 3) moving at v from every shape; fills ``f`` (P, 3),
    ``Kx = -df/dx``, ``Cv = -df/dv`` (P, 3, 3), ``gap`` (P,) the largest penetration and
    ``shape_force`` (S, 3) the force on the cable from each shape."""
    P, S = x.shape[0], shapes.shape[0]
    for p in range(P):
        for a in range(3):
            f[p, a] = 0.0
            for b in range(3):
                Kx[p, a, b] = 0.0
                Cv[p, a, b] = 0.0
        gap[p] = -1e300
    for s in range(S):
        for a in range(3):
            shape_force[s, a] = 0.0
    for s in range(S):
        sh = shapes[s]
        kind = int(sh[0])
        org = sh[6:9]
        Rm = sh[9:18].reshape(3, 3)
        vs, om = sh[18:21], sh[21:24]
        W = np.array([[0.0, -om[2], om[1]], [om[2], 0.0, -om[0]], [-om[1], om[0], 0.0]])
        for p in range(P):
            dx = x[p] - org
            ql = Rm.T @ dx
            d, nl, Gl = _local(kind, sh[1], sh[2], sh[3], sh[4], sh[5], ql)
            g = radius - d
            if g > gap[p]:
                gap[p] = g
            if g <= 0.0:
                continue
            n = Rm @ nl
            G = Rm @ Gl @ Rm.T
            w = v[p] - (vs + W @ dx)
            nw = n[0] * w[0] + n[1] * w[1] + n[2] * w[2]
            N = k[p] * g - c[p] * nw
            if N <= 0.0:
                continue
            wG = w @ G
            nW = n @ W
            dNdx = -k[p] * n - c[p] * (wG - nW)
            dNdv = -c[p] * n
            fp = N * n
            dfdx = np.outer(n, dNdx) + N * G
            dfdv = np.outer(n, dNdv)
            if mu > 0.0:
                vt = w - nw * n
                sv = math.sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2] + eps * eps)
                Pn = np.eye(3) - np.outer(n, n)
                dvtdx = -(Pn @ W) - nw * G - np.outer(n, wG)
                Sm = np.eye(3) / sv - np.outer(vt, vt) / sv ** 3
                fp = fp - mu * N * vt / sv
                dfdx = dfdx - mu * (np.outer(vt, dNdx) / sv + N * (Sm @ dvtdx))
                dfdv = dfdv - mu * (np.outer(vt, dNdv) / sv + N * (Sm @ Pn))
            for a in range(3):
                f[p, a] += fp[a]
                shape_force[s, a] += fp[a]
                for b in range(3):
                    Kx[p, a, b] -= dfdx[a, b]
                    Cv[p, a, b] -= dfdv[a, b]
