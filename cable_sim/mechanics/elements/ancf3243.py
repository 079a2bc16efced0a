"""Fully parameterized 3-D ANCF beam element of Shabana & Yakoub (2001), "ANCF 3243".

Two nodes, each carrying the position ``r`` and the gradients ``r_x, r_y, r_z``
(paper Eq. 1): 8 nodal vectors, 24 coordinates an element.  The position field is
``r = S(x, y, z) e`` (Eq. 2), cubic Hermite in ``x`` and linear in ``y, z``.

Elastic forces follow from the Green-Lagrange strain ``eps = 1/2 (F^T F - I)`` (Eq. 6)
and the St. Venant-Kirchhoff law ``sigma = D eps`` (Eqs. 7-8), integrated over the
volume.  Because ``eps`` is linear in the Gram matrix ``A = X X^T`` of the element's
nodal vectors ``X`` (8 x 3), the strain energy is quadratic in ``A`` and the volume
integral collapses, once per mesh, into a constant 4th-order tensor ``C`` (8^4 numbers an
element).  Force and Jacobian are then a few batched products, with no Gauss loop at run
time (the precomputation of Garcia-Vallejo et al. 2004, the paper's ref. [5]):

    S_hat = C : A - S_hat0                  (8 x 8,  S_hat = dU/dA)
    f_int = 2 S_hat X                       (8 x 3,  = sum_g w_g F_g S_g dN_g^T)
    K     = 2 S_hat (x) I3 + 4 X^T C X      (24 x 24)

Quadrature (stated per integrand, straight reference element):
* strain energy / internal force: ``G = dN J0^-1`` is quadratic in xi and affine in the
  section coordinates, so the energy integrand ``G G G G`` has degree 8 in xi and total
  degree 4 in (y, z): 5 Gauss points along the axis and ``section.quadrature(4)`` (3 x 3
  Gauss on a rectangle; 3 radii x 5 angles on a disk or annulus) are exact.
* mass matrix and gravity: ``N N^T det J0`` has degree 6 in xi (up to 10 on a curved
  reference, where ``det J0`` varies: the 5-point rule's error there goes with the reference
  curvature times the element length) and total degree 2 (3 curved) in (y, z); the
  stiffness rule is used.
* Poisson part under ``integration = "poisson_split"``: 5 points on the beam axis only
  (one point in the section), the remedy of Chrono's ChElementBeamANCF_3243
  (Gerstmayr & Shabana; Nachbagauer et al. 2011): the elasticity matrix is split into a
  Poisson-free part ``D0 = diag(E, E, E, G, G, G)`` integrated fully and the Poisson coupling
  ``Dv = D - D0`` integrated on the axis, where bending strains vanish, which removes
  Poisson locking in bending.  With nu = 0 (``G = E / 2``, the paper's cable) ``Dv = 0``
  and both schemes are identical.

Structural damping is Kelvin-Voigt on the strain rate, ``S_d = tau D eps_dot``; at small
strain it is stiffness-proportional Rayleigh damping with modal ratio ``tau omega / 2``.

Strain is reported in each point's local orthonormal material frame: ``J0 = Q R`` (QR of
the reference Jacobian), ``G = dN R^-1``, so ``eps_11`` is the axial strain of the beam.
"""

import numpy as np

from cable_sim.mechanics.elements.base import ForceKernel, compiled_kernels
from cable_sim.mechanics.elements.registry import KERNEL_IDS
from cable_sim.mechanics.quadrature import gauss_unit

#: Gauss points along the axis and the section rule's degree; see the module docstring.
N_AXIAL, SECTION_DEGREE = 5, 4


def shape_functions(xi, y, z, length):
    """Shape functions and their derivatives in element coordinates (x, y, z).

    Parameters
    ----------
    xi, y, z : ndarray, shape (n,)
        xi in [0, 1] along the axis; y, z section offsets (width and height directions), m.

    Returns
    -------
    N : ndarray, shape (n, 8)
    dN : ndarray, shape (n, 8, 3)
        ``dN[:, I, k] = dN_I / dx_k`` with ``x = length xi``.
    """
    l = length
    xi2, xi3 = xi * xi, xi * xi * xi
    zero = np.zeros_like(xi)
    N = np.stack([1 - 3 * xi2 + 2 * xi3, l * (xi - 2 * xi2 + xi3), y * (1 - xi), z * (1 - xi),
                  3 * xi2 - 2 * xi3, l * (xi3 - xi2), y * xi, z * xi], axis=1)
    dNx = np.stack([(-6 * xi + 6 * xi2) / l, 1 - 4 * xi + 3 * xi2, -y / l, -z / l,
                    (6 * xi - 6 * xi2) / l, 3 * xi2 - 2 * xi, y / l, z / l], axis=1)
    dNy = np.stack([zero, zero, 1 - xi, zero, zero, zero, xi, zero], axis=1)
    dNz = np.stack([zero, zero, zero, 1 - xi, zero, zero, zero, xi], axis=1)
    return N, np.stack([dNx, dNy, dNz], axis=2)


def elasticity_tensors(material):
    """Isotropic elasticity tensor split into Poisson-free and Poisson parts.

    Returns
    -------
    D0, Dv : ndarray, shape (3, 3, 3, 3)
        ``D0`` is Voigt ``diag(E, E, E, G, G, G)`` (engineering shear); ``Dv = D - D0``.
    """
    E = material.youngs_modulus
    lam, mu = material.lame()
    d = np.eye(3)
    iso = lambda a, b: (a * np.einsum("kl,mn->klmn", d, d)
                        + b * (np.einsum("km,ln->klmn", d, d) + np.einsum("kn,lm->klmn", d, d)))
    D = iso(lam, mu)
    D0 = iso(0.0, mu)
    for k in range(3):  # axial terms E instead of 2 mu (equal when nu = 0)
        D0[k, k, k, k] = E
    return D0, D - D0


class ANCF3243:
    """A mesh of Shabana-Yakoub 3-D ANCF beam elements (see ``base.Element``).

    Parameters
    ----------
    ref_nodes : ndarray, shape (n_nodes, 4, 3)
        Reference (stress-free) nodal vectors ``r, r_x, r_y, r_z`` in the world frame, m.
    connectivity : ndarray of int, shape (n_elements, 2)
        Element e joins nodes ``connectivity[e]``, consecutive (``(k, k + 1)``); several
        cables are several chains, with no element across a break.
    lengths : ndarray, shape (n_elements,)
        Element lengths along the reference axis, m.
    section : cable_sim.mechanics.section.Section
        Rectangle, circle or annulus; integrated with its exact rule.
    material : cable_sim.mechanics.material.Material
    damping : float
        Kelvin-Voigt retardation time ``tau``, s.
    kernels : {"numba", "numpy"}
        Compiled kernels for the global force and Jacobian (numpy when numba is missing).
    integration : {"poisson_split", "full", "default"}
        See the module docstring (``default`` is ``poisson_split``).
    """

    kind = "ancf3243"
    vectors = ("r", "r_x", "r_y", "r_z")
    nodes_per_element = 2
    torsion = True
    constraint_kinds = frozenset({"position", "tangent", "section", "full"})
    n_vectors = 8

    @staticmethod
    def node_fractions(n_elements):
        """Arc-length fractions of a chain's nodes: its element ends, shape (n + 1,)."""
        return np.linspace(0.0, 1.0, n_elements + 1)

    @staticmethod
    def reference_vectors(p, t, n1, n2):
        """``r, r_x, r_y, r_z`` of each node: the point and the unit frame there."""
        return np.stack([p, t, n1, n2], axis=1)

    def __init__(self, ref_nodes, connectivity, lengths, section, material, damping=0.0,
                 kernels="numba", integration="default"):
        self.ref_nodes = np.asarray(ref_nodes, float)
        conn = np.asarray(connectivity, np.int64).reshape(-1, 2)
        if np.any(conn[:, 1] != conn[:, 0] + 1):
            raise ValueError("ancf3243 elements join consecutive nodes")
        self.first = np.ascontiguousarray(conn[:, 0])
        self.lengths = np.asarray(lengths, float)
        self.n_nodes = len(self.ref_nodes)
        self.coords_per_node = 12
        self.n = 12 * self.n_nodes
        self.section, self.material = section, material
        self.density = float(material.density)
        self.E, self.G = float(material.youngs_modulus), float(material.shear_modulus)
        integration = "poisson_split" if integration == "default" else integration
        self.integration = integration
        self.damping = float(damping)
        self.n_elements = len(self.lengths)
        self.element_dofs = 12 * self.first[:, None] + np.arange(24)[None, :]
        X0 = self.element_vectors(self.ref_nodes.reshape(-1))
        D0, Dv = elasticity_tensors(material)
        if integration == "full":
            C, self.mass, self.unit_load = self._integrate(X0, D0 + Dv, N_AXIAL, SECTION_DEGREE,
                                                           True)
        elif integration == "poisson_split":
            C, self.mass, self.unit_load = self._integrate(X0, D0, N_AXIAL, SECTION_DEGREE, True)
            C = C + self._integrate(X0, Dv, N_AXIAL, None, False)[0]
        else:
            raise ValueError(f"unknown integration scheme {integration!r}")
        ne = self.n_elements
        nb = compiled_kernels("_ancf3243_numba", kernels)
        self.kernels = "numpy" if kernels == "numba" and nb is None else kernels
        self._C = C.reshape(ne, 64, 64)
        # Layout (e, K, I, J, L) = C[e, K, I, L, J] so that both Jacobian products are plain
        # batched matmuls (see jacobians()).
        self._P = C.transpose(0, 1, 2, 4, 3).reshape(ne, 8, 512)
        self._Cs = None if nb is None else nb.symmetric_tensor(C)
        self._A0 = np.einsum("eia,eja->eij", X0, X0).reshape(ne, 64)
        # S_hat(A0) = 0 exactly: the reference shape is stress free, however curved.
        self._S0 = (self._C @ self._A0[:, :, None]).reshape(ne, 8, 8)
        self.kernel = (None if nb is None else
                       ForceKernel(KERNEL_IDS[self.kind],
                                   *nb.kernel_arrays(self._Cs, self._S0, self.first)))

    # --- precomputation -------------------------------------------------------------
    def _integrate(self, X0, D, n_axial, degree, with_mass):
        """Constant tensors by Gauss quadrature over every element at once; ``degree`` of
        the section rule, or None for the beam axis alone (the centroid carrying the area,
        exact to degree 1: every section here is centrally symmetric)."""
        xa, wa = gauss_unit(n_axial)
        if degree is None:
            ys, zs, ws = np.zeros(1), np.zeros(1), np.full(1, float(self.section.area))
        else:
            ys, zs, ws = self.section.quadrature(degree)
        w = np.repeat(wa, len(ws)) * np.tile(ws, n_axial)           # (ng,), m^2
        ne, ng = self.n_elements, len(w)
        l = self.lengths[:, None]
        xi = np.broadcast_to(np.repeat(xa, len(ws)), (ne, ng)).ravel()
        y = np.broadcast_to(np.tile(ys, n_axial), (ne, ng)).ravel()
        z = np.broadcast_to(np.tile(zs, n_axial), (ne, ng)).ravel()
        lrep = np.broadcast_to(l, (ne, ng)).ravel()
        N, dN = shape_functions(xi, y, z, lrep)
        N, dN = N.reshape(ne, ng, 8), dN.reshape(ne, ng, 8, 3)
        J0 = np.einsum("eia,egik->egak", X0, dN)          # d r0 / d(x, y, z), (ne, ng, 3, 3)
        detJ = np.linalg.det(J0)
        if np.any(detJ <= 0):
            raise ValueError("reference configuration is inverted or degenerate "
                             "(det of the reference gradient <= 0)")
        G = self._local_gradients(dN, J0)                   # (ne, ng, 8, 3)
        W = w[None, :] * detJ * l                            # dV weights, (ne, ng)
        Y = np.einsum("egik,egjl->egijkl", G, G).reshape(ne, ng, 64, 9)
        H = Y @ D.reshape(9, 9)
        C = 0.25 * np.einsum("eg,egap,egbp->eab", W, Y, H)
        C = C.reshape(ne, 8, 8, 8, 8)
        mass = unit = None
        if with_mass:
            mass = self.density * np.einsum("eg,egi,egj->eij", W, N, N)
            unit = self.density * np.einsum("eg,egi->ei", W, N)
        return C, mass, unit

    @staticmethod
    def _local_gradients(dN, J0):
        """``dN R^-1`` with ``J0 = Q R``: derivatives along the local orthonormal frame."""
        Q, R = np.linalg.qr(J0)
        sign = np.sign(np.einsum("...ii->...i", R))  # positive diagonal -> unique frame
        R = R * sign[..., :, None]
        return np.swapaxes(np.linalg.solve(np.swapaxes(R, -1, -2), np.swapaxes(dN, -1, -2)),
                           -1, -2)

    # --- run time ---------------------------------------------------------------------
    def element_vectors(self, q):
        """Element nodal vectors from the cable's coordinates.

        Parameters
        ----------
        q : ndarray, shape (12 * n_nodes,)

        Returns
        -------
        X : ndarray, shape (n_elements, 8, 3)
        """
        qn = q.reshape(-1, 4, 3)
        return np.concatenate([qn[self.first], qn[self.first + 1]], axis=1)

    def stress_resultant(self, X, V=None):
        """``S_hat = dU/dA`` (elastic) and its Kelvin-Voigt counterpart, shape (ne, 8, 8)."""
        ne = self.n_elements
        A = X @ np.swapaxes(X, 1, 2)
        S = (self._C @ A.reshape(ne, 64, 1)).reshape(ne, 8, 8) - self._S0
        if V is None or self.damping == 0.0:
            return S, None
        Adot = V @ np.swapaxes(X, 1, 2)
        Adot = Adot + np.swapaxes(Adot, 1, 2)
        Sd = self.damping * (self._C @ Adot.reshape(ne, 64, 1)).reshape(ne, 8, 8)
        return S, Sd

    def forces(self, X, V=None):
        """Internal elastic plus damping force, shape (ne, 8, 3) (opposes deformation)."""
        S, Sd = self.stress_resultant(X, V)
        if Sd is not None:
            S = S + Sd
        return 2.0 * S @ X

    def jacobians(self, X, V=None):
        """Internal force and its derivatives with respect to coordinates and velocities.

        Returns
        -------
        f : ndarray, shape (ne, 8, 3)
        K : ndarray, shape (ne, 24, 24)
            ``d f / d q_e`` (element dof order: nodal vector, then component).
        Cd : ndarray, shape (ne, 24, 24) or None
            ``d f / d q_e_dot``; None without damping.
        """
        ne = self.n_elements
        S, Sd = self.stress_resultant(X, V)
        # T[e, a, I, J, L] = sum_K X[e, K, a] C[e, K, I, L, J]
        T = (np.swapaxes(X, 1, 2) @ self._P).reshape(ne, 192, 8)
        Kmat = 4.0 * (T @ X).reshape(ne, 3, 8, 8, 3).transpose(0, 2, 1, 3, 4)  # (e, I, a, J, b)
        eye = np.eye(3)
        Stot = S if Sd is None else S + Sd
        K = Kmat + 2.0 * Stot[:, :, None, :, None] * eye[None, None, :, None, :]
        Cd = None
        if Sd is not None:
            tau = self.damping
            K = K + 4.0 * tau * (T @ V).reshape(ne, 3, 8, 8, 3).transpose(0, 2, 1, 3, 4)
            Cd = (tau * Kmat).reshape(ne, 24, 24)
        return 2.0 * Stot @ X, K.reshape(ne, 24, 24), Cd

    def global_forces(self, q, v=None):
        """Internal force of the whole chain from its coordinates, shape (12 * n_nodes,)."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf3243_numba as nb
            tau = self.damping if v is not None else 0.0
            return nb.global_forces(q, q if v is None else v, self._Cs, self._S0, tau,
                                     self.first)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        return self.scatter(self.forces(X, V))

    def global_jacobians(self, q, v=None):
        """Internal force (n,) and element Jacobians (ne, 24, 24) w.r.t. q and v (or None)."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf3243_numba as nb
            tau = self.damping if v is not None else 0.0
            f, K, Cd = nb.global_jacobians(q, q if v is None else v, self._Cs, self._P,
                                            self._S0, tau, self.first)
            return f, K, (Cd if tau != 0.0 else None)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        f, K, Cd = self.jacobians(X, V)
        return self.scatter(f), K, Cd

    def scatter(self, fe):
        """Sum element vectors (ne, 8, 3) into the global vector (12 n_nodes,), no loop.

        Each fancy-indexed add touches distinct nodes (an element's first nodes are
        distinct, and so are its second nodes), so ``+=`` is exact.
        """
        out = np.zeros((self.n_nodes, 12))
        fe = fe.reshape(-1, 2, 12)
        out[self.first] += fe[:, 0]
        out[self.first + 1] += fe[:, 1]
        return out.reshape(-1)

    def strain_energy(self, X):
        """Elastic strain energy of every element, J, shape (ne,)."""
        # U = 1/2 (A - A0) : C : (A - A0), since S_hat = C : (A - A0) and U(A0) = 0.
        ne = self.n_elements
        dA = (X @ np.swapaxes(X, 1, 2)).reshape(ne, 64) - self._A0
        return 0.5 * np.einsum("ea,eab,eb->e", dA, self._C, dA)

    def strain_at(self, X, element, xi, y, z):
        """Green-Lagrange strain tensor at points in the local material frame (Eq. 6).

        Parameters
        ----------
        X : ndarray, shape (n_elements, 8, 3)
        element : ndarray of int, shape (n,)
        xi, y, z : ndarray, shape (n,)
            Axial position in [0, 1] and section offsets in m (local y along width, z along
            height).

        Returns
        -------
        eps : ndarray, shape (n, 3, 3)
        """
        G = self.point_gradients(element, xi, y, z)
        F = np.einsum("nia,nik->nak", X[element], G)
        return 0.5 * (np.swapaxes(F, 1, 2) @ F - np.eye(3))

    def point_gradients(self, element, xi, y, z):
        """``G = dN R^-1`` at given points (constant in time), shape (n, 8, 3)."""
        element = np.asarray(element, int)
        l = self.lengths[element]
        N, dN = shape_functions(np.asarray(xi, float), np.asarray(y, float),
                                np.asarray(z, float), l)
        X0 = self.element_vectors(self.ref_nodes.reshape(-1))[element]
        J0 = np.einsum("nia,nik->nak", X0, dN)
        return self._local_gradients(dN, J0)

    def strain_operator(self, element, xi, y, z):
        """``X (..., ne, 8, 3) -> eps (..., n, 3, 3)`` at fixed material points (leading dims,
        e.g. time, broadcast), gradients precomputed."""
        element = np.asarray(element, int)
        G = self.point_gradients(element, xi, y, z)
        eye = np.eye(3)

        def strain(X):
            F = np.einsum("...nia,nik->...nak", X[..., element, :, :], G)
            return 0.5 * (np.swapaxes(F, -1, -2) @ F - eye)
        return strain

    def section_frames_at(self, X, element, xi):
        """Unit tangent, width and height directions (n, 3, 3), columns, world: ``r_x`` and
        ``r_y`` at the axis point, Gram-Schmidt orthonormalised."""
        element = np.asarray(element, int)
        xi = np.asarray(xi, float)
        zero = np.zeros_like(xi)
        _, dN = shape_functions(xi, zero, zero, self.lengths[element])
        # X may carry leading (state) dimensions: (..., E, k, 3) -> frames (..., n, 3, 3)
        F = np.einsum("...nia,nik->...nak", X[..., element, :, :], dN)  # columns r_x, r_y, r_z
        t = F[..., 0] / np.linalg.norm(F[..., 0], axis=-1, keepdims=True)
        w = F[..., 1] - np.einsum("...a,...a->...", F[..., 1], t)[..., None] * t
        w = w / np.linalg.norm(w, axis=-1, keepdims=True)
        return np.stack([t, w, np.cross(t, w)], axis=-1)

    def positions_at(self, X, element, xi, y=0.0, z=0.0):
        """World positions of material points, shape (..., n, 3) for ``X`` (..., E, k, 3)."""
        element = np.asarray(element, int)
        xi = np.asarray(xi, float)
        y = np.broadcast_to(np.asarray(y, float), xi.shape)
        z = np.broadcast_to(np.asarray(z, float), xi.shape)
        N, _ = shape_functions(xi, y, z, self.lengths[element])
        return np.einsum("ni,...nia->...na", N, X[..., element, :, :])

