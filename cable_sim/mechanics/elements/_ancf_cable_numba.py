"""Compiled kernels for the ANCF cable (the numpy path in ``ancf_cable.py`` is the reference).

The same formulas as ``_cable_terms.axial_terms``, ``bending_iso`` and ``bending_framed``, fused
into one pass over elements and integration points.  Nothing is allocated inside the loops
(scalar arithmetic on 3-vectors, work arrays allocated once per call), and the mesh
constants travel in two arrays, because unboxing each array argument of a call from Python
costs about 0.15 us, comparable to the whole force of a small mesh (``bench_kernels.py``).
Tests check the kernels against the numpy path to 1e-12.

``data`` (built by ``ANCFCable``) is ``(floats, ints)`` (``kernel_arrays``): ``ints`` =
``[ne, ng, dofs (ne, 12)...]``, the element coordinates; ``floats`` = ``[EA, C1, C2,
pack (ne, ng, NPACK)...]`` with ``C1 = E Iz``, ``C2 = E Iy`` and per integration point the row

    [dN/dx (4), d2N/dx2 (4), wA, wB, g0, t0 (3), n1 (3), n2 (3), kappa0 (2), framed]

(``wA``, ``wB``: axial and bending quadrature weights times ``ds0/dxi``; ``framed`` 1.0 where
the element uses the section frame, see the ``ancf_cable`` docstring).  ``kernel_force(q, v,
tau, floats, ints)`` is the entry point for a kernel table that dispatches by number (a
cached njit function cannot take another njit function as an argument).
"""

import numpy as np

from cable_sim.mechanics.jit import inline, njit
from cable_sim.mechanics.elements._ancf_cable_numba_layout import (
    D1, D2, FRAMED, G0, K0, N1, N2, NPACK, T0, WA, WB)


@inline
def _gather(q, de, X):
    for i in range(12):
        X[i] = q[de[i]]


@inline
def _line(X, p, o):
    """sum_i p[o + i] X_i (a centre-line derivative) as three scalars; X flat (12,)."""
    x = p[o] * X[0] + p[o + 1] * X[3] + p[o + 2] * X[6] + p[o + 3] * X[9]
    y = p[o] * X[1] + p[o + 1] * X[4] + p[o + 2] * X[7] + p[o + 3] * X[10]
    z = p[o] * X[2] + p[o + 1] * X[5] + p[o + 2] * X[8] + p[o + 3] * X[11]
    return x, y, z


@inline
def _framed_grad(ax, ay, az, bx, by, bz, g0, p, o):
    """kappa = k . e_i (n_i at p[o:o+3]) and its gradient d/d(a, b), as 7 scalars."""
    g = np.sqrt(ax * ax + ay * ay + az * az)
    tx, ty, tz = ax / g, ay / g, az / g
    t0x, t0y, t0z = p[T0], p[T0 + 1], p[T0 + 2]
    nx, ny, nz = p[o], p[o + 1], p[o + 2]
    d = 1.0 + t0x * tx + t0y * ty + t0z * tz
    wx, wy, wz = t0x + tx, t0y + ty, t0z + tz
    mi = tx * nx + ty * ny + tz * nz
    al = mi / d
    ex, ey, ez = nx - al * wx, ny - al * wy, nz - al * wz
    B = bx * wx + by * wy + bz * wz
    h = bx * ex + by * ey + bz * ez
    c = mi * B / (d * d)
    ux = -(B * nx + mi * bx) / d + c * t0x
    uy = -(B * ny + mi * by) / d + c * t0y
    uz = -(B * nz + mi * bz) / d + c * t0z
    s = tx * ux + ty * uy + tz * uz + h      # P u - h t = u - (t.u + h) t
    den = g * g0
    r = 1.0 / (g * den)
    return (h / den, (ux - s * tx) * r, (uy - s * ty) * r, (uz - s * tz) * r,
            ex / den, ey / den, ez / den)


@njit
def mesh_force(q, v, tau, dofs, pk, EA, C1, C2):
    """Internal elastic + damping force of the whole mesh, shape (n,)."""
    ne, ng = pk.shape[0], pk.shape[1]
    f = np.zeros(q.shape[0])
    damped = tau != 0.0
    # one work allocation (each costs about as much as an element's arithmetic)
    wk = np.zeros(36)
    X = wk[0:12]
    V = wk[12:24]
    fe = wk[24:36]
    for e in range(ne):
        de = dofs[e]
        _gather(q, de, X)
        if damped:
            _gather(v, de, V)
        for i in range(12):
            fe[i] = 0.0
        for gp in range(ng):
            p = pk[e, gp]
            wa, wb, g0 = p[WA], p[WB], p[G0]
            ax, ay, az = _line(X, p, D1)
            gg = np.sqrt(ax * ax + ay * ay + az * az)
            ig = 1.0 / gg
            tx, ty, tz = ax * ig, ay * ig, az * ig
            adx = ady = adz = ta = 0.0
            if damped:
                adx, ady, adz = _line(V, p, D1)
                ta = tx * adx + ty * ady + tz * adz
            Fax = Fay = Faz = Fbx = Fby = Fbz = 0.0
            if wa != 0.0:
                Nf = EA * (gg / g0 - 1.0 + tau * ta / g0) * wa / g0
                Fax, Fay, Faz = Nf * tx, Nf * ty, Nf * tz
            if wb != 0.0:
                bx, by, bz = _line(X, p, D2)
                bdx = bdy = bdz = 0.0
                if damped:
                    bdx, bdy, bdz = _line(V, p, D2)
                if p[FRAMED] == 0.0:
                    igg0 = ig / g0
                    beta = tx * bx + ty * by + tz * bz
                    sig = beta * ig * igg0
                    kx, ky, kz = (bx - beta * tx) * igg0, (by - beta * ty) * igg0, (bz - beta * tz) * igg0
                    mx, my, mz = kx, ky, kz
                    if damped:
                        # P dk/dt = P z - k (t . ad) / g,  z = bd / (g g0) - sig ad
                        zx, zy, zz = bdx * igg0 - sig * adx, bdy * igg0 - sig * ady, bdz * igg0 - sig * adz
                        tzz = tx * zx + ty * zy + tz * zz
                        r = ta * ig
                        mx += tau * (zx - tzz * tx - kx * r)
                        my += tau * (zy - tzz * ty - ky * r)
                        mz += tau * (zz - tzz * tz - kz * r)
                    cw = C1 * wb
                    mx, my, mz = cw * mx, cw * my, cw * mz
                    km = (kx * mx + ky * my + kz * mz) * ig
                    Fax += -sig * mx - km * tx
                    Fay += -sig * my - km * ty
                    Faz += -sig * mz - km * tz
                    Fbx, Fby, Fbz = mx * igg0, my * igg0, mz * igg0
                else:
                    for i in range(2):
                        kap, g1, g2, g3, g4, g5, g6 = _framed_grad(
                            ax, ay, az, bx, by, bz, g0, p, N1 if i == 0 else N2)
                        M = kap - p[K0 + i]
                        if damped:
                            M += tau * (g1 * adx + g2 * ady + g3 * adz + g4 * bdx + g5 * bdy + g6 * bdz)
                        M *= (C1 if i == 0 else C2) * wb
                        Fax += M * g1
                        Fay += M * g2
                        Faz += M * g3
                        Fbx += M * g4
                        Fby += M * g5
                        Fbz += M * g6
            for i in range(4):
                d1 = p[D1 + i]
                d2 = p[D2 + i]
                fe[3 * i] += d1 * Fax + d2 * Fbx
                fe[3 * i + 1] += d1 * Fay + d2 * Fby
                fe[3 * i + 2] += d1 * Faz + d2 * Fbz
        for i in range(12):
            f[de[i]] += fe[i]
    return f


# --- Jacobians -----------------------------------------------------------------------------

@inline
def _axial_jac(a, ad, g0, EA, tau, damped, w, f6, Kg, Cg):
    """Axial term at one point, weighted by w, into f6[0:3], Kg[0:3, 0:3], Cg[0:3, 0:3]."""
    g = np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    tx, ty, tz = a[0] / g, a[1] / g, a[2] / g
    ta = tx * ad[0] + ty * ad[1] + tz * ad[2]
    Nf = EA * (g / g0 - 1.0 + tau * ta / g0)
    t = (tx, ty, tz)
    cN = w * Nf / (g * g0)
    cE = w * EA / g0
    for r in range(3):
        f6[r] += w * Nf * t[r] / g0
        for c in range(3):
            dr = t[c] / g0
            if damped:
                dr += tau * (ad[c] - ta * t[c]) / (g * g0)
            Kg[r, c] += cE * t[r] * dr - cN * t[r] * t[c]
        Kg[r, r] += cN
    if damped:
        cC = w * tau * EA / (g0 * g0)
        for r in range(3):
            for c in range(3):
                Cg[r, c] += cC * t[r] * t[c]


@inline
def _iso_jac(a, b, ad, bd, g0, C, tau, damped, w, f6, Kg, Cg, W3, W33):
    """Frame-free bending at one point (see bending_iso), weighted by w, added to
    f6 (6,), Kg (6, 6), Cg (6, 6).  W3 (8, 3) and W33 (5, 3, 3) are work arrays, indexed
    directly (array views would cost a reference-count update each)."""
    g = np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    ig = 1.0 / g
    gg0 = g * g0
    igg0 = 1.0 / gg0
    for c in range(3):
        W3[0, c] = a[c] * ig                                   # t
    beta = W3[0, 0] * b[0] + W3[0, 1] * b[1] + W3[0, 2] * b[2]
    sig = beta * ig * igg0
    r3 = ig * ig * igg0
    for c in range(3):
        tc = W3[0, c]
        W3[1, c] = (b[c] - beta * tc) * igg0                   # k
        W3[3, c] = (b[c] - 3.0 * beta * tc) * r3               # d sig / d a
        W3[4, c] = tc * ig * igg0                              # d sig / d b
        W3[2, c] = C * W3[1, c]                                # m
    for r in range(3):
        tr, kr = W3[0, r], W3[1, r]
        for c in range(3):
            P = (1.0 if r == c else 0.0) - tr * W3[0, c]
            W33[0, r, c] = P
            Ja = -sig * P - (tr * W3[1, c] + kr * W3[0, c]) * ig
            W33[1, r, c] = Ja
            W33[2, r, c] = C * Ja                              # d m / d a
            W33[3, r, c] = C * igg0 * P                        # d m / d b
    ta = 0.0
    if damped:
        ta = W3[0, 0] * ad[0] + W3[0, 1] * ad[1] + W3[0, 2] * ad[2]
        for c in range(3):
            W3[5, c] = bd[c] * igg0 - sig * ad[c]              # z
        tzz = W3[0, 0] * W3[5, 0] + W3[0, 1] * W3[5, 1] + W3[0, 2] * W3[5, 2]
        ct = C * tau
        tag = ta * ig
        for c in range(3):
            W3[5, c] -= tzz * W3[0, c]                         # P z
            W3[6, c] = ad[c] - ta * W3[0, c]                   # P ad
            W3[2, c] += ct * (W3[5, c] - W3[1, c] * tag)       # m += tau C P dk/dt
        ci = ig * igg0
        for r in range(3):
            for c in range(3):
                W33[4, r, c] = bd[r] * W3[0, c] * ci + ad[r] * W3[3, c]
        for r in range(3):
            for c in range(3):
                px = W33[0, r, 0] * W33[4, 0, c] + W33[0, r, 1] * W33[4, 1, c] + W33[0, r, 2] * W33[4, 2, c]
                dkd = (-(tzz * W33[0, r, c] + W3[0, r] * W3[5, c]) * ig - px - W33[1, r, c] * tag
                       - W3[1, r] * (W3[6, c] - ta * W3[0, c]) * ig * ig)
                W33[2, r, c] += ct * dkd
                W33[3, r, c] += ct * (-W3[6, r] * W3[4, c] - W33[0, r, c] * tag * igg0)
    km = W3[1, 0] * W3[2, 0] + W3[1, 1] * W3[2, 1] + W3[1, 2] * W3[2, 2]
    kmg = km * ig
    for c in range(3):
        f6[c] += w * (-sig * W3[2, c] - W3[0, c] * kmg)
        f6[3 + c] += w * W3[2, c] * igg0
    kg2 = km * ig * ig
    for c in range(3):
        mJa = W3[2, 0] * W33[1, 0, c] + W3[2, 1] * W33[1, 1, c] + W3[2, 2] * W33[1, 2, c]
        kdma = W3[1, 0] * W33[2, 0, c] + W3[1, 1] * W33[2, 1, c] + W3[1, 2] * W33[2, 2, c]
        mJb = (W3[2, 0] * W33[0, 0, c] + W3[2, 1] * W33[0, 1, c] + W3[2, 2] * W33[0, 2, c]) * igg0
        kdmb = W3[1, 0] * W33[3, 0, c] + W3[1, 1] * W33[3, 1, c] + W3[1, 2] * W33[3, 2, c]
        sa = (mJa + kdma) * ig
        sb = (mJb + kdmb) * ig
        tc = W3[0, c]
        for r in range(3):
            tr, mr = W3[0, r], W3[2, r]
            Kg[r, c] += w * (-mr * W3[3, c] - sig * W33[2, r, c] - W33[0, r, c] * kg2
                             - tr * sa + tr * tc * kg2)
            Kg[r, 3 + c] += w * (-mr * W3[4, c] - sig * W33[3, r, c] - tr * sb)
            Kg[3 + r, c] += w * (W33[2, r, c] - mr * tc * ig) * igg0
            Kg[3 + r, 3 + c] += w * W33[3, r, c] * igg0
    if damped:
        ct = w * C * tau
        kk = W3[1, 0] * W3[1, 0] + W3[1, 1] * W3[1, 1] + W3[1, 2] * W3[1, 2]
        for c in range(3):
            # k^T (d m / d ad) and k^T (d m / d bd), per unit ct (k . t = 0, P k = k)
            tc, kc = W3[0, c], W3[1, c]
            sa = (-sig * kc - kk * tc * ig) * ig
            sb = kc * igg0 * ig
            for r in range(3):
                P = W33[0, r, c]
                dmd_a = -sig * P - W3[1, r] * tc * ig
                Cg[r, c] += ct * (-sig * dmd_a - W3[0, r] * sa)
                Cg[r, 3 + c] += ct * (-sig * P * igg0 - W3[0, r] * sb)
                Cg[3 + r, c] += ct * dmd_a * igg0
                Cg[3 + r, 3 + c] += ct * P * igg0 * igg0


@inline
def _framed_hess(a, b, g0, p, o, grad, H, W3, W33):
    """kappa (returned), gradient (6,) and Hessian (6, 6) of the framed bending strain
    for the section direction at p[o:o+3] (see curvature_components).  W3 (8, 3) and
    W33 (5, 3, 3) are work arrays, indexed directly: rows of W3 are t, w, e, q, u, P u, n, t0;
    W33 holds Hh = d2h/dt2, JT = du/db, P, Hh P."""
    g = np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    ig = 1.0 / g
    for c in range(3):
        W3[0, c] = a[c] * ig
        W3[6, c] = p[o + c]
        W3[7, c] = p[T0 + c]
    d = 1.0 + W3[7, 0] * W3[0, 0] + W3[7, 1] * W3[0, 1] + W3[7, 2] * W3[0, 2]
    id_ = 1.0 / d
    mi = W3[0, 0] * W3[6, 0] + W3[0, 1] * W3[6, 1] + W3[0, 2] * W3[6, 2]
    al = mi * id_
    for c in range(3):
        W3[1, c] = W3[7, c] + W3[0, c]
        W3[2, c] = W3[6, c] - al * W3[1, c]
    B = b[0] * W3[1, 0] + b[1] * W3[1, 1] + b[2] * W3[1, 2]
    h = b[0] * W3[2, 0] + b[1] * W3[2, 1] + b[2] * W3[2, 2]
    cc = mi * B * id_ * id_
    for c in range(3):
        W3[3, c] = B * W3[6, c] + mi * b[c]
        W3[4, c] = -W3[3, c] * id_ + cc * W3[7, c]
    tu = W3[0, 0] * W3[4, 0] + W3[0, 1] * W3[4, 1] + W3[0, 2] * W3[4, 2]
    iden = ig / g0
    s2 = ig * iden
    for c in range(3):
        W3[5, c] = W3[4, c] - tu * W3[0, c]
        grad[c] = (W3[5, c] - h * W3[0, c]) * s2
        grad[3 + c] = W3[2, c] * iden
    c2 = 2.0 * cc * id_
    id2 = id_ * id_
    ad2 = al * id_
    for r in range(3):
        nr, br, qr, t0r, tr = W3[6, r], b[r], W3[3, r], W3[7, r], W3[0, r]
        for c in range(3):
            W33[0, r, c] = (-(nr * b[c] + br * W3[6, c]) * id_
                            + (qr * W3[7, c] + t0r * W3[3, c]) * id2 - c2 * t0r * W3[7, c])
            W33[1, r, c] = -(nr * W3[1, c]) * id_ + ad2 * t0r * W3[1, c]
            W33[2, r, c] = (1.0 if r == c else 0.0) - tr * W3[0, c]
        W33[1, r, r] -= al
    for r in range(3):
        for c in range(3):
            W33[3, r, c] = W33[0, r, 0] * W33[2, 0, c] + W33[0, r, 1] * W33[2, 1, c] + W33[0, r, 2] * W33[2, 2, c]
    s3 = ig * s2
    ctu = tu + h
    for r in range(3):
        tr, pur = W3[0, r], W3[5, r]
        for c in range(3):
            php = W33[2, r, 0] * W33[3, 0, c] + W33[2, r, 1] * W33[3, 1, c] + W33[2, r, 2] * W33[3, 2, c]
            pj = W33[2, r, 0] * W33[1, 0, c] + W33[2, r, 1] * W33[1, 1, c] + W33[2, r, 2] * W33[1, 2, c]
            H[r, c] = (-ctu * W33[2, r, c] - 2.0 * (tr * W3[5, c] + pur * W3[0, c]) + php
                       + 2.0 * h * tr * W3[0, c]) * s3
            hab = (pj - tr * W3[2, c]) * s2
            H[r, 3 + c] = hab
            H[3 + c, r] = hab
            H[3 + r, 3 + c] = 0.0
    return h * iden


@inline
def _assemble(p, Kg, nq, Kl, sym):
    """Kl += B^T Kg B with B = [dN (x) I3; d2N (x) I3] (first nq rows/cols of Kg used).

    ``Kl`` (3, 3, 4, 4) holds the element matrix as [r, c, J, I] (entry (3I + r, 3J + c)):
    for each 3x3 block entry the 4x4 nodal matrix is a rank-2 update with contiguous
    rows, and Kg's four values stay in registers.  With ``sym`` (Kg symmetric) only the
    entries c >= r are formed; ``_unpack`` mirrors them and writes the (12, 12) layout."""
    for r in range(3):
        for c in range(r if sym else 0, 3):
            k11 = Kg[r, c]
            if nq == 6:
                k12 = Kg[r, 3 + c]
                k21 = Kg[3 + r, c]
                k22 = Kg[3 + r, 3 + c]
                for J in range(4):
                    e1 = p[D1 + J]
                    e2 = p[D2 + J]
                    u = e1 * k11 + e2 * k12
                    v = e1 * k21 + e2 * k22
                    for I in range(4):
                        Kl[r, c, J, I] += p[D1 + I] * u + p[D2 + I] * v
            else:
                for J in range(4):
                    u = p[D1 + J] * k11
                    for I in range(4):
                        Kl[r, c, J, I] += p[D1 + I] * u


@inline
def _unpack(Kl, Ke, sym):
    """Ke (12, 12) from the [r, c, J, I] layout of ``_assemble`` (mirrored if ``sym``)."""
    for I in range(4):
        for r in range(3):
            for J in range(4):
                for c in range(3):
                    if sym and c < r:
                        Ke[3 * I + r, 3 * J + c] = Kl[c, r, I, J]
                    else:
                        Ke[3 * I + r, 3 * J + c] = Kl[r, c, J, I]


@njit
def mesh_jacobians(q, v, tau, dofs, pk, EA, C1, C2):
    """Internal force (n,), K = df/dq (ne, 12, 12), Cd = df/dv (ne, 12, 12) (zero if tau = 0)."""
    ne, ng = pk.shape[0], pk.shape[1]
    f = np.zeros(q.shape[0])
    K = np.zeros((ne, 12, 12))
    Cd = np.zeros((ne, 12, 12))
    damped = tau != 0.0
    # one work allocation, carved into views (each allocation costs about as much as an
    # element's arithmetic on a small mesh)
    wk = np.zeros(12 + 12 + 4 * 3 + 6 + 2 * 36 + 6 + 36 + 24 + 45 + 12 + 2 * 144)
    X = wk[0:12]
    V = wk[12:24]
    a = wk[24:27]
    b = wk[27:30]
    ad = wk[30:33]
    bd = wk[33:36]
    f6 = wk[36:42]
    Kg = wk[42:78].reshape(6, 6)
    Cg = wk[78:114].reshape(6, 6)
    grad = wk[114:120]
    Hk = wk[120:156].reshape(6, 6)
    W3 = wk[156:180].reshape(8, 3)
    W33 = wk[180:225].reshape(5, 3, 3)
    fe = wk[225:237]
    Kl = wk[237:381].reshape(3, 3, 4, 4)
    Cl = wk[381:525].reshape(3, 3, 4, 4)
    for e in range(ne):
        de = dofs[e]
        _gather(q, de, X)
        if damped:
            _gather(v, de, V)
        Kl[:] = 0.0
        if damped:
            Cl[:] = 0.0
        for i in range(12):
            fe[i] = 0.0
        for gp in range(ng):
            p = pk[e, gp]
            wa, wb, g0 = p[WA], p[WB], p[G0]
            a[0], a[1], a[2] = _line(X, p, D1)
            if damped:
                ad[0], ad[1], ad[2] = _line(V, p, D1)
            nq = 6 if wb != 0.0 else 3
            for r in range(6):
                f6[r] = 0.0
            for r in range(nq):
                for c in range(nq):
                    Kg[r, c] = 0.0
                    if damped:
                        Cg[r, c] = 0.0
            if wa != 0.0:
                _axial_jac(a, ad, g0, EA, tau, damped, wa, f6, Kg, Cg)
            if wb != 0.0:
                b[0], b[1], b[2] = _line(X, p, D2)
                if damped:
                    bd[0], bd[1], bd[2] = _line(V, p, D2)
                if p[FRAMED] == 0.0:
                    _iso_jac(a, b, ad, bd, g0, C1, tau, damped, wb, f6, Kg, Cg, W3, W33)
                else:
                    for i in range(2):
                        kap = _framed_hess(a, b, g0, p, N1 if i == 0 else N2, grad, Hk, W3, W33)
                        Ci = (C1 if i == 0 else C2) * wb
                        M = kap - p[K0 + i]
                        if damped:
                            for r in range(3):
                                M += tau * (grad[r] * ad[r] + grad[3 + r] * bd[r])
                        M *= Ci
                        for r in range(6):
                            f6[r] += M * grad[r]
                        for c in range(6):
                            dg = grad[c]
                            if damped:
                                for s in range(3):
                                    dg += tau * (Hk[c, s] * ad[s] + Hk[c, 3 + s] * bd[s])
                            for r in range(6):
                                Kg[r, c] += Ci * grad[r] * dg + M * Hk[r, c]
                                if damped:
                                    Cg[r, c] += tau * Ci * grad[r] * grad[c]
            for i in range(4):
                d1 = p[D1 + i]
                d2 = p[D2 + i]
                for c in range(3):
                    fe[3 * i + c] += d1 * f6[c] + d2 * f6[3 + c]
            _assemble(p, Kg, nq, Kl, not damped)
            if damped:
                _assemble(p, Cg, nq, Cl, True)
        _unpack(Kl, K[e], not damped)
        if damped:
            _unpack(Cl, Cd[e], True)
        for i in range(12):
            f[de[i]] += fe[i]
    return f, K, Cd


# --- flat-array entry points (the kernel bundle) ------------------------------------------

@njit
def kernel_force(q, v, tau, floats, ints):
    """Internal force (n,) from the flat arrays of ``kernel_arrays``."""
    ne, ng = ints[0], ints[1]
    dofs = ints[2:].reshape(ne, 12)
    pk = floats[3:].reshape(ne, ng, NPACK)
    return mesh_force(q, v, tau, dofs, pk, floats[0], floats[1], floats[2])


@njit
def kernel_jacobians(q, v, tau, floats, ints):
    """``mesh_jacobians`` from the flat arrays of ``kernel_arrays``."""
    ne, ng = ints[0], ints[1]
    dofs = ints[2:].reshape(ne, 12)
    pk = floats[3:].reshape(ne, ng, NPACK)
    return mesh_jacobians(q, v, tau, dofs, pk, floats[0], floats[1], floats[2])
