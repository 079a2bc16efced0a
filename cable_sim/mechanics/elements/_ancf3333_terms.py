"""Constants, shape functions, elasticity split and integration terms of the "ancf3333" element.

The element and its integration schemes are described in ``ancf3333``'s module docstring;
this module holds the pieces its precomputation and strain recovery share.
"""

import numpy as np

#: Nodal vectors an element (3 nodes x (r, r_y, r_z)).
NV = 9
#: Gauss points along the axis of the exact rule and the section degree of its integrand.
N_AXIAL, SECTION_DEGREE = 5, 4
#: Mass / gravity integrand: degree 9 in xi, 3 across the section (see module docstring).
N_AXIAL_MASS, SECTION_DEGREE_MASS = 5, 3
#: Chrono's ChElementBeamANCF_3333 rule: NP = 3 along the axis, NT = 2 (degree 3) across.
N_AXIAL_CHRONO, SECTION_DEGREE_CHRONO = 3, 3
#: Element-block size of the precomputation: bounds its temporary arrays (about 30 MB a
#: block with a 75-point rule) for long meshes; not a per-element loop.
_BLOCK = 64
#: (9, 1) mask of the position rows (r_1, r_2, r_3) of an element's nodal vectors.
_R_ROWS = np.array([1.0, 0, 0, 1, 0, 0, 1, 0, 0])[:, None]

#: Gauss points along the axis of the selectively reduced terms ("reduced", "reduced_shear").
N_AXIAL_REDUCED = 2

INTEGRATION_SCHEMES = ("reduced", "poisson_split", "reduced_shear", "full", "chrono")
DEFAULT_INTEGRATION = "reduced"


def shape_functions(xi, y, z, length):
    """Shape functions and derivatives in element coordinates (x, y, z), x = length * xi.

    Parameters
    ----------
    xi : ndarray, shape (n,)
        In [0, 1] along the element (0 start node, 1/2 middle node, 1 end node).
    y, z : ndarray, shape (n,)
        Section coordinates, m.
    length : ndarray, shape (n,) or float
        Element reference length, m.

    Returns
    -------
    N : ndarray, shape (n, 9)
        In the element's dof order (r_1, r_y1, r_z1, r_2, r_y2, r_z2, r_3, r_y3, r_z3).
    dN : ndarray, shape (n, 9, 3)
        ``dN[:, I, k] = dN_I / dx_k``.
    """
    xi, y, z = np.broadcast_arrays(*(np.asarray(a, float) for a in (xi, y, z)))
    l = np.broadcast_to(np.asarray(length, float), xi.shape)
    L = np.stack([(1 - xi) * (1 - 2 * xi), 4 * xi * (1 - xi), xi * (2 * xi - 1)], axis=1)
    dL = np.stack([4 * xi - 3, 4 - 8 * xi, 4 * xi - 1], axis=1) / l[:, None]
    one, zero = np.ones_like(xi), np.zeros_like(xi)
    lin = np.stack([one, y, z], axis=1)                      # (n, 3): factor of r, r_y, r_z
    N = (L[:, :, None] * lin[:, None, :]).reshape(-1, NV)
    dNx = (dL[:, :, None] * lin[:, None, :]).reshape(-1, NV)
    ey = np.stack([zero, one, zero], axis=1)
    ez = np.stack([zero, zero, one], axis=1)
    dNy = (L[:, :, None] * ey[:, None, :]).reshape(-1, NV)
    dNz = (L[:, :, None] * ez[:, None, :]).reshape(-1, NV)
    return N, np.stack([dNx, dNy, dNz], axis=2)


def elasticity_tensors(material):
    """Isotropic elasticity tensor split into Poisson-free and Poisson parts (Chrono's D0/Dv).

    Returns
    -------
    D0, Dv : ndarray, shape (3, 3, 3, 3)
        ``D0`` is Voigt ``diag(E, E, E, G, G, G)`` (engineering shear, no shear correction
        factor); ``Dv = D - D0`` is non-zero in the normal-normal block only and vanishes
        for nu = 0.
    """
    lam, mu = material.lame()
    d = np.eye(3)
    dd = np.einsum("kl,mn->klmn", d, d)
    sym = np.einsum("km,ln->klmn", d, d) + np.einsum("kn,lm->klmn", d, d)
    D = lam * dd + mu * sym
    D0 = mu * sym
    for k in range(3):   # axial terms E instead of 2 mu (equal for nu = 0)
        D0[k, k, k, k] = material.youngs_modulus
    return D0, D - D0


def _component_mask(comps):
    """(3, 3) symmetric 0/1 mask of the strain components ``comps`` ((k, l) pairs)."""
    mask = np.zeros((3, 3))
    for k, l in comps:
        mask[k, l] = mask[l, k] = 1.0
    return mask


def _part(D, comps):
    """D restricted to the strain components ``comps`` (list of (k, l), k <= l) on both sides."""
    mask = _component_mask(comps)
    return D * mask[:, :, None, None] * mask[None, None, :, :]


def integration_terms(integration, material):
    """The integration scheme as (D (3, 3, 3, 3), axial Gauss points, section degree or
    None for the axis) terms whose constant tensors add up to C; see the module docstring."""
    D0, Dv = elasticity_tensors(material)
    if integration == "full":
        return [(D0 + Dv, N_AXIAL, SECTION_DEGREE)]
    if integration == "poisson_split":
        return [(D0, N_AXIAL, SECTION_DEGREE), (Dv, N_AXIAL, None)]
    if integration == "chrono":
        return [(D0, N_AXIAL_CHRONO, SECTION_DEGREE_CHRONO), (Dv, N_AXIAL_CHRONO, None)]
    if integration == "reduced_shear":
        Dr = _part(D0, [(0, 1), (0, 2)])
        return [(D0 - Dr, N_AXIAL, SECTION_DEGREE), (Dr, N_AXIAL_REDUCED, SECTION_DEGREE),
                (Dv, N_AXIAL, None)]
    if integration == "reduced":
        Dr = _part(D0, [(0, 0), (0, 1), (0, 2)])
        return [(D0 - Dr, N_AXIAL, SECTION_DEGREE), (Dr, N_AXIAL_REDUCED, SECTION_DEGREE),
                (Dv, N_AXIAL_REDUCED, None)]
    raise ValueError(f"unknown integration scheme {integration!r}; "
                     f"expected 'default' or one of {INTEGRATION_SCHEMES}")


def _shifted(X):
    """Element vectors with the start node's position subtracted from the three positions.

    X (ne, 9, 3) -> (ne, 9, 3).  Exact in exact arithmetic: the r-type rows of ``G`` sum to
    zero at every point (``sum_i L_i' = 0``, ``sum_i dL_i/dy = 0``), so ``C`` annihilates
    a common translation of the positions and ``f = 2 S X`` and ``X^T C X`` do not change.
    Numerically it removes the cancellation ``C : A - C : A0`` of the large ``r . r`` terms
    of an element far from the origin (|r|^2 / l^2 digits lost otherwise, 1e4 for a 5 cm
    element 5 m away), which otherwise sets the round-off floor of the residual.
    """
    return X - X[..., :1, :] * _R_ROWS


def _local_gradients(dN, J0):
    """``dN R^-1`` with ``J0 = Q R`` (positive diagonal): derivatives along the local
    orthonormal frame Q.  dN (..., 9, 3), J0 (..., 3, 3) -> (..., 9, 3)."""
    Q, R = np.linalg.qr(J0)
    sign = np.sign(np.einsum("...ii->...i", R))  # positive diagonal -> unique frame
    R = R * sign[..., :, None]
    return np.swapaxes(np.linalg.solve(np.swapaxes(R, -1, -2), np.swapaxes(dN, -1, -2)),
                       -1, -2)
