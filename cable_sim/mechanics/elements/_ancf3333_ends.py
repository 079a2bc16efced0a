"""Fibre strain at a held end of an ANCF 3333 chain from the support's force and torque.

The element's own strain at a chain end is the linear extrapolation of its two reduced
Gauss points' values (``ANCF3333.strain_at``): its curvature is linear in an element, so a
held end whose bending moment varies along the first element (a clamp or a bracket near a
load, a contact) is off by ``O(h^2)``; measured on the KR16 dress pack's bracket at 8
elements (0.105 m), the side fibre's bending strain 1.2 % low against the support's torque,
and its axial strain -7.7e-4 where the support's axial force gives -3.1e-4.

The support's generalized reaction ``R`` on the end node's coordinates ``(r, r_y, r_z)``
(the constraint forces the stepper's multipliers give) is the force ``F`` (on ``r``) and the
torque ``tau = r_y x R_y + r_z x R_z`` (virtual work under a rotation of the section, whose
vectors move by ``dtheta x r_y``, ``dtheta x r_z``) that the support applies to the cable.
A rigid motion about the held point is in the element's space, so both are the discrete
solution's exact end resultants by global equilibrium, and converge with the loads'
distribution, not with the end's curvature.  With ``s = +1`` at the chain's last node
(``-1`` at its first), the section's resultants there are ``n = s F``, ``m = s tau``; with
``(t, w, h)`` the end's section frame (``ANCF3333.section_frames_at``) and the
Euler-Bernoulli relations of the element's Poisson-free bending stiffness (``D0``: NGG's
enhanced continuum approach),

    eps_axis = (n . t) / (E A),   eps_bend(y, z) = -y (m . h) / (E I_z) + z (m . w) / (E I_y).

The recovered axial strain is ``eps_axis + eps_bend(y, z) + q(y, z)`` with ``q`` the
element's own second-order part at that fibre (the Green-Lagrange ``1/2 (y kappa)^2``:
``q = 1/2 (eps00(y, z) + eps00(-y, -z)) - eps00(0, 0)``, the part even in ``(y, z)``); the
other components (shear, section) stay the element's.  The Kelvin-Voigt part of the torque
and force (``tau_d d/dt``) is removed with the element's own strain rate at the fibre (the
strain is quadratic in the coordinates, so ``(eps(X + V) - eps(X - V)) / 2`` is its exact
rate).
"""

import numpy as np


def end_strain_operator(el, element, end, y, z):
    """``(X, R, V) -> eps (..., n, 3, 3)`` at held chain ends of an ``ANCF3333`` mesh.

    Parameters
    ----------
    el : ANCF3333
    element, end : array of int, shape (n,)
        The element and which of its end nodes (0 its first, 1 its last) is held.
    y, z : array, shape (n,)
        The fibres' section offsets, m.

    The callable takes ``X, V`` (..., ne, 9, 3) and ``R`` (..., n, 9), the support's
    generalized force on the node's ``(r, r_y, r_z)``.
    """
    element = np.asarray(element, np.int64).reshape(-1)
    end = np.asarray(end, np.int64).reshape(-1)
    y = np.broadcast_to(np.asarray(y, float), end.shape).copy()
    z = np.broadcast_to(np.asarray(z, float), end.shape).copy()
    xi = end.astype(float)
    n = len(end)
    # the fibre, its mirror through the centroid and the centroid, one operator (3n points)
    op = el.strain_operator(np.tile(element, 3), np.tile(xi, 3),
                            np.concatenate([y, -y, 0.0 * y]), np.concatenate([z, -z, 0.0 * z]))
    node = np.where(end == 0, 0, 2)                    # start or end node of the element
    s = np.where(end == 0, -1.0, 1.0)
    sec, mat = el.section, el.material
    EA, EIy, EIz = (mat.youngs_modulus * c for c in (sec.area, sec.Iy, sec.Iz))
    tau_d = el.damping
    fibre = el.strain_operator(element, xi, y, z) if tau_d != 0.0 else None

    def axial(X, R):
        """Recovered axial strain eps_00 (..., n) from the resultants, and the element's."""
        eps = op(X)
        e00 = eps[..., 0, 0]
        fib, mir, cen = e00[..., :n], e00[..., n: 2 * n], e00[..., 2 * n:]
        F = R[..., 0:3]
        ry, rz = X[..., element, 3 * node + 1, :], X[..., element, 3 * node + 2, :]
        tau = np.cross(ry, R[..., 3:6]) + np.cross(rz, R[..., 6:9])
        fr = el.section_frames_at(X, element, xi)      # (..., n, 3, 3): columns t, w, h
        nt = s * np.einsum("...a,...a->...", F, fr[..., 0])
        mw = s * np.einsum("...a,...a->...", tau, fr[..., 1])
        mh = s * np.einsum("...a,...a->...", tau, fr[..., 2])
        rec = nt / EA - y * mh / EIz + z * mw / EIy + 0.5 * (fib + mir) - cen
        return rec, eps[..., :n, :, :]

    def strain(X, R, V=None):
        R = np.asarray(R, float)
        rec, eps = axial(X, R)
        if V is not None and tau_d != 0.0:
            # the resultants carry the Kelvin-Voigt stress tau_d E eps_dot: remove its part
            # (the element's rate of the fibre's axial strain, exact for a quadratic)
            rate = 0.5 * (fibre(X + V)[..., 0, 0] - fibre(X - V)[..., 0, 0])
            rec = rec - tau_d * rate
        out = np.array(eps, copy=True)
        out[..., 0, 0] = rec
        return out

    return strain
