"""Quadrature rules, shape functions and the batched energy densities of the "ancf_cable" element.

The formulas are described in ``ancf_cable``'s module docstring
(NOTES.md, Eqs. N1-N5); these are the numpy versions, the tested reference of the compiled
kernels in ``_ancf_cable_numba``.

Quadrature along the axis (per element, on [0, 1]; straight reference so ``g0 = 1``):

* mass ``rho A int N N^T ds0``: degree 6 -> 4 Gauss points exact; 5 are used so that curved
  references (where ``g0`` varies) are integrated to the same order as their geometry.
  Gravity ``rho A int N ds0``: degree 3, exact with the same rule.
* axial energy, default 3-point Lobatto (xi = 0, 1/2, 1; exact to degree 3): deliberately
  *under*-integrated.  ``g^2`` is a quartic in xi, so the integrand ``(g - 1)^2`` behaves like
  a degree-8 polynomial (``(g^2 - 1)^2 / (g + 1)^2``); 5 Gauss points would integrate it
  (exactly for the Green strain), but then a bent element must be inextensible at 5 points,
  which a cubic cannot be: membrane locking.  Measured on a slender cantilever (L/h = 100,
  Mattiasson's tip load P L^2/EI = 1 ... 10): 5 Gauss points give tip displacements 0.9 - 1.3 %
  and clamp strains 7 - 21 % too small with 4 elements; 3 Lobatto points 0.01 - 0.07 % and
  0.2 - 1.3 % (NOTES.md).  Linearised, the rule is exact for the constant and linear axial
  strain modes; only the quadratic axial-strain mode (an axial vibration far above the
  bending range) is 2.5 times too stiff.  It is also Exudyn's ``useReducedOrderIntegration =
  2`` ("A4-B3").  Two Gauss points would leave that mode with no stiffness (hourglass).
* bending energy, default 3 Gauss points (exact to degree 5): ``|r' x r''|^2`` is degree 6
  (``r'`` quadratic, ``r''`` linear), divided by ``g^4 = 1 + O(eps0)``; in the small-deflection
  limit the integrand is ``EI w''^2``, degree 2, exact.  4 points (``"reduced4"``) change
  Mattiasson's tip displacements by at most 1.2e-4 relative and the clamp strain by 1e-3 with
  2 - 4 elements, by < 2e-6 from 8 elements on; not worth the two extra points.
* The two rules share xi = 1/2: 5 distinct points per element (``union_rule``).
* ``integration`` alternatives: ``"reduced4"`` (3 Lobatto / 4 Gauss), ``"full"``
  (5 Gauss / 4 Gauss: every integrand exact in the inextensible limit, and locking),
  ``"exudyn"`` (5 Gauss / 3 Gauss, Exudyn's default "A9-B5").
"""

import numpy as np

# --- quadrature ---------------------------------------------------------------------------

def _gauss(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _lobatto(n):
    if n == 3:
        return np.array([0.0, 0.5, 1.0]), np.array([1.0, 4.0, 1.0]) / 6.0
    if n == 4:
        s = 0.5 / np.sqrt(5.0)
        return np.array([0.0, 0.5 - s, 0.5 + s, 1.0]), np.array([1.0, 5.0, 5.0, 1.0]) / 12.0
    raise ValueError("Lobatto rules with 3 or 4 points only")


_RULES = {"gauss": _gauss, "lobatto": _lobatto}

#: integration name -> (axial rule, bending rule); see the module docstring.
SCHEMES = {
    "reduced": (("lobatto", 3), ("gauss", 3)),
    "reduced4": (("lobatto", 3), ("gauss", 4)),
    "full": (("gauss", 5), ("gauss", 4)),
    "exudyn": (("gauss", 5), ("gauss", 3)),
}
DEFAULT_SCHEME = "reduced"
N_MASS = 5


def union_rule(axial, bending):
    """Points of both rules merged, with separate weights for the two energy terms.

    Returns
    -------
    xi, w_axial, w_bending : ndarray, shape (ng,)
        A weight is zero where a point belongs to the other rule only.
    """
    xa, wa = _RULES[axial[0]](axial[1])
    xb, wb = _RULES[bending[0]](bending[1])
    xi = np.unique(np.round(np.concatenate([xa, xb]), 14))
    WA, WB = np.zeros(len(xi)), np.zeros(len(xi))
    WA[np.searchsorted(xi, np.round(xa, 14))] = wa
    WB[np.searchsorted(xi, np.round(xb, 14))] = wb
    return xi, WA, WB


# --- shape functions ----------------------------------------------------------------------

def hermite(xi, length):
    """Shape functions and their x-derivatives.

    Parameters
    ----------
    xi, length : ndarray, broadcastable, shape (...)

    Returns
    -------
    N, dN, ddN : ndarray, shape (..., 4)
        ``N``, ``dN/dx``, ``d^2N/dx^2`` for the nodal vectors ``(r_A, r_x_A, r_B, r_x_B)``.
    """
    xi, l = np.broadcast_arrays(np.asarray(xi, float), np.asarray(length, float))
    x2, x3 = xi * xi, xi * xi * xi
    N = np.stack([1 - 3 * x2 + 2 * x3, l * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, l * (x3 - x2)], -1)
    dN = np.stack([(6 * x2 - 6 * xi) / l, 1 - 4 * xi + 3 * x2, (6 * xi - 6 * x2) / l,
                   3 * x2 - 2 * xi], -1)
    ddN = np.stack([(12 * xi - 6) / l**2, (6 * xi - 4) / l, (6 - 12 * xi) / l**2,
                    (6 * xi - 2) / l], -1)
    return N, dN, ddN


# --- small batched vector algebra (leading dims broadcast) --------------------------------

def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _outer(a, b):
    return a[..., :, None] * b[..., None, :]


def _mv(M, v):
    return np.einsum("...ij,...j->...i", M, v)


def _vm(v, M):
    return np.einsum("...i,...ij->...j", v, M)


def _s(x):
    """Scalar field (...) -> (..., 1, 1) for scaling 3x3 blocks."""
    return np.asarray(x)[..., None, None]


_I3 = np.eye(3)


def _minimal(t_from, t_to, vs):
    """The vectors ``vs`` (each perpendicular to ``t_from``) under the minimal rotation
    taking ``t_from`` to ``t_to``, and its denominator ``1 + t_from . t_to``."""
    den = 1.0 + _dot(t_from, t_to)
    s = t_from + t_to
    with np.errstate(divide="ignore", invalid="ignore"):
        return [v - (_dot(t_to, v) / den)[..., None] * s for v in vs], den


def minimal_rotation(t_from, t_to, v):
    """Minimal rotation of ``v`` (perpendicular to ``t_from``) taking ``t_from`` to ``t_to``.

    ``R v = v - (t_to . v) / (1 + t_from . t_to) (t_from + t_to)`` for ``v . t_from = 0``
    (unit vectors, shape (..., 3)).  Undefined (not finite) for ``t_to = -t_from``; the
    section's directions there: ``section_directions``.
    """
    return _minimal(t_from, t_to, (v,))[0][0]


def section_directions(t_from, t_to, n1, n2):
    """The section's width and height directions ``n1``, ``n2`` carried by the tangent's
    minimal rotation (``minimal_rotation``, both at once); where the tangent reversed
    (``t_to = -t_from``), the half turn about ``n1`` (the limit of the minimal rotation
    when the tangent turns about that axis, e.g. a planar fold about the width direction)."""
    (e1, e2), den = _minimal(t_from, t_to, (n1, n2))
    turned = ~(den > 1e-14)
    if turned.any():   # seldom: no tangent reversed, no half turn to compute
        e1 = np.where(turned[..., None], 2.0 * _dot(n1, n1)[..., None] * n1 - n1, e1)
        e2 = np.where(turned[..., None], 2.0 * _dot(n1, n2)[..., None] * n1 - n2, e2)
    return e1, e2


# --- per-point strain measures and their derivatives --------------------------------------
# Everything below acts on the centre-line derivatives at integration points: a = r',
# b = r'' (and their rates ad, bd), shape (..., 3); results are per unit reference arc length.

def axial_terms(a, ad, g0, EA, tau, jac):
    """Axial force density ``fa = dW/da`` and its 3x3 Jacobians (K_aa, Cd_aa)."""
    g = np.linalg.norm(a, axis=-1)
    t = a / g[..., None]
    eps = g / g0 - 1.0
    rate = 0.0 if ad is None else _dot(t, ad) / g0
    Nf = EA * (eps + tau * rate)
    fa = (Nf / g0)[..., None] * t
    if not jac:
        return fa, None, None
    P = _I3 - _outer(t, t)
    dr = t / g0[..., None]
    if ad is not None and tau != 0.0:
        dr = dr + tau * (_mv(P, ad) / (g * g0)[..., None])
    K = _s(EA / g0) * _outer(t, dr) + _s(Nf / (g * g0)) * P
    C = None if ad is None or tau == 0.0 else _s(tau * EA / g0**2) * _outer(t, t)
    return fa, K, C


def bending_iso(a, b, ad, bd, g0, C, tau, jac):
    """Frame-free bending (isotropic section, straight reference), W = C/2 |k|^2.

    Returns
    -------
    f : ndarray, shape (..., 2, 3)
        ``(dW/da, dW/db)`` plus the damping force ``tau C J^T P dk/dt``.
    K, Cd : ndarray, shape (..., 2, 3, 2, 3) or None
        ``d f / d(a, b)`` and ``d f / d(ad, bd)``.
    """
    g = np.linalg.norm(a, axis=-1)
    gg0 = g * g0
    t = a / g[..., None]
    P = _I3 - _outer(t, t)
    beta = _dot(t, b)
    sig = beta / (g * gg0)                       # (t.b) / (g^2 g0)
    k = _mv(P, b) / gg0[..., None]
    damped = ad is not None and tau != 0.0
    if damped:
        ta = _dot(t, ad)
        z = bd / gg0[..., None] - sig[..., None] * ad
        Pz = _mv(P, z)
        kd = Pz - k * (ta / g)[..., None]        # P dk/dt
        m = C * (k + tau * kd)
    else:
        m = C * k
    km = _dot(k, m)
    fa = -sig[..., None] * m - t * (km / g)[..., None]
    fb = m / gg0[..., None]
    f = np.stack([fa, fb], axis=-2)
    if not jac:
        return f, None, None
    Ja = -_s(sig) * P - (_outer(t, k) + _outer(k, t)) / _s(g)
    Jb = P / _s(gg0)
    dsig_a = (b - 3.0 * beta[..., None] * t) / (g * g * gg0)[..., None]
    dsig_b = t / (g * gg0)[..., None]
    dm_a, dm_b = C * Ja, C * Jb
    if damped:
        dkd_a = (-(_s(_dot(t, z)) * P + _outer(t, Pz)) / _s(g)
                 - P @ (_outer(bd, t) / _s(g * gg0) + _outer(ad, dsig_a))
                 - Ja * _s(ta / g)
                 - _outer(k, _mv(P, ad) - ta[..., None] * t) / _s(g * g))
        dkd_b = -_outer(_mv(P, ad), dsig_b) - P * _s(ta / (g * gg0))
        dm_a = dm_a + tau * C * dkd_a
        dm_b = dm_b + tau * C * dkd_b
    K = np.empty(a.shape[:-1] + (2, 3, 2, 3))
    K[..., 0, :, 0, :] = (-_outer(m, dsig_a) - _s(sig) * dm_a - P * _s(km / (g * g))
                          - _outer(t, _vm(m, Ja) + _vm(k, dm_a)) / _s(g)
                          + _outer(t, t) * _s(km / (g * g)))
    K[..., 0, :, 1, :] = (-_outer(m, dsig_b) - _s(sig) * dm_b
                          - _outer(t, _vm(m, Jb) + _vm(k, dm_b)) / _s(g))
    K[..., 1, :, 0, :] = dm_a / _s(gg0) - _outer(m, t) / _s(g * gg0)
    K[..., 1, :, 1, :] = dm_b / _s(gg0)
    Cd = None
    if damped:
        dmd_a = tau * C * (-_s(sig) * P - _outer(k, t) / _s(g))
        dmd_b = tau * C * P / _s(gg0)
        Cd = np.empty_like(K)
        Cd[..., 0, :, 0, :] = -_s(sig) * dmd_a - _outer(t, _vm(k, dmd_a)) / _s(g)
        Cd[..., 0, :, 1, :] = -_s(sig) * dmd_b - _outer(t, _vm(k, dmd_b)) / _s(g)
        Cd[..., 1, :, 0, :] = dmd_a / _s(gg0)
        Cd[..., 1, :, 1, :] = dmd_b / _s(gg0)
    return f, K, Cd


def _k_jacobian(a, b, g0):
    """Curvature vector ``k = P b / (g g0)`` (..., 3) and ``J[..., p, c, j] = d k_j / d u_pc``
    with ``u = (a, b)``, shape (..., 2, 3, 3); third return unused (None)."""
    g = np.linalg.norm(a, axis=-1)
    t = a / g[..., None]
    P = _I3 - _outer(t, t)
    sig = _dot(t, b) / (g * g * g0)
    k = _mv(P, b) / (g * g0)[..., None]
    Ja = -_s(sig) * P - (_outer(t, k) + _outer(k, t)) / _s(g)
    Jb = P / _s(g * g0)
    return k, np.stack([np.swapaxes(Ja, -1, -2), np.swapaxes(Jb, -1, -2)], -3), None


def curvature_components(a, b, g0, t0, n, jac):
    """Bending strain ``kappa = k . e`` in the minimal-rotation frame and its derivatives.

    Parameters
    ----------
    a, b : ndarray, shape (..., 3)
    g0 : ndarray, shape (...)
    t0, n : ndarray, shape (..., 3)
        Reference tangent and reference section direction (n . t0 = 0) at the point.

    Returns
    -------
    kappa : ndarray, shape (...)
    grad : ndarray, shape (..., 2, 3)
        ``(d kappa/da, d kappa/db)``.
    hess : ndarray, shape (..., 2, 3, 2, 3) or None
    """
    g = np.linalg.norm(a, axis=-1)
    t = a / g[..., None]
    P = _I3 - _outer(t, t)
    d = 1.0 + _dot(t0, t)
    w = t0 + t
    mi = _dot(t, n)
    e = n - (mi / d)[..., None] * w
    B = _dot(b, w)
    h = _dot(b, e)
    # u = d h / d t (t unconstrained); h is linear in b
    q = B[..., None] * n + mi[..., None] * b
    u = -q / d[..., None] + (mi * B / d**2)[..., None] * t0
    Pu = _mv(P, u)
    den = g * g0
    kappa = h / den
    grad = np.stack([(Pu - h[..., None] * t) / (g * den)[..., None], e / den[..., None]], -2)
    if not jac:
        return kappa, grad, None
    Hh = (-(_outer(n, b) + _outer(b, n)) / _s(d)
          + (_outer(q, t0) + _outer(t0, q)) / _s(d * d)
          - _outer(t0, t0) * _s(2.0 * mi * B / d**3))
    JT = -(_outer(n, w) + _s(mi) * _I3) / _s(d) + _outer(t0, w) * _s(mi / d**2)
    H = np.zeros(a.shape[:-1] + (2, 3, 2, 3))
    H[..., 0, :, 0, :] = (-_s(_dot(t, u) + h) * P - 2.0 * (_outer(t, Pu) + _outer(Pu, t))
                          + P @ Hh @ P + 2.0 * _s(h) * _outer(t, t)) / _s(g * g * den)
    Hab = (P @ JT - _outer(t, e)) / _s(g * den)
    H[..., 0, :, 1, :] = Hab
    H[..., 1, :, 0, :] = np.swapaxes(Hab, -1, -2)
    return kappa, grad, H


def bending_framed(a, b, ad, bd, g0, t0, n1, n2, k0, C, tau, jac):
    """Bending in the minimal-rotation section frame, W = 1/2 sum_i C_i (kappa_i - kappa0_i)^2.

    ``k0`` (..., 2) reference components, ``C`` (2,) = (E Iz, E Iy).  Same returns as
    ``bending_iso``.
    """
    f = 0.0
    K = Cd = None
    damped = ad is not None and tau != 0.0
    ud = np.stack([ad, bd], -2) if damped else None
    for i, n in enumerate((n1, n2)):
        kap, G, H = curvature_components(a, b, g0, t0, n, jac or damped)
        rate = np.einsum("...pa,...pa->...", G, ud) if damped else 0.0
        M = C[i] * (kap - k0[..., i] + tau * rate)
        f = f + M[..., None, None] * G
        if not jac:
            continue
        dG = G
        if damped:
            dG = G + tau * np.einsum("...pamb,...mb->...pa", H, ud)
        Ki = C[i] * np.einsum("...pa,...qb->...paqb", G, dG) + M[..., None, None, None, None] * H
        K = Ki if K is None else K + Ki
        if damped:
            Ci = tau * C[i] * np.einsum("...pa,...qb->...paqb", G, G)
            Cd = Ci if Cd is None else Cd + Ci
    return f, K, Cd
