"""Three-node quadratic 3-D ANCF beam with section gradients, "ANCF 3333".

The element of Nachbagauer, Gruber & Gerstmayr (2013), "Structural and continuum mechanics
approaches for a 3D shear deformable ANCF beam finite element: application to static and
linearized dynamic examples", J. Comput. Nonlinear Dynam. 8(2) 021004 (NGG below), as
implemented in Project Chrono's ``ChElementBeamANCF_3333``.  Each node carries the position
``r`` and the two section gradients ``r_y = dr/dy``, ``r_z = dr/dz`` (9 coordinates a node);
an element has a start, a middle (mid-length) and an end node, 27 coordinates, and shares its
end nodes with its neighbours.  Equation numbers (E1)-(E6) are those of NOTES.md.  The
position field (E1), NGG's continuum-mechanics element

    r(xi, y, z) = sum_i L_i(xi) (r_i + y r_y,i + z r_z,i) = sum_I N_I(xi, y, z) X_I,

``L_1 = (1 - xi)(1 - 2 xi)``, ``L_2 = 4 xi (1 - xi)``, ``L_3 = xi (2 xi - 1)``, xi in [0, 1]
along the element (x = l xi) and ``y, z`` in metres across the section, is quadratic along
the axis and linear across the section; ``X`` (9 x 3) stacks the element's nodal vectors
``(r_1, r_y1, r_z1, r_2, ..., r_z3)`` (the dof order of ``element_dofs``).  The tangent
``r_x`` is *not* a coordinate: it is interpolated, continuous across nodes only through
``r`` (a C0 element), and the sections may shear against it.

Strain and energy (E2)-(E4), the paper's full 3-D Green-Lagrange strain (torsion and section
deformation included; local axes 0 = axis, 1 = width, 2 = height below): ``F = X^T G``
with ``G = dN R^-1`` (``J0 = Q R`` the QR of the reference Jacobian ``J0 = dr0/d(x, y, z)``,
diagonal of R positive), so that F maps the local orthonormal material frame to the world;
``eps = 1/2 (F^T F - I) = 1/2 G^T (A - A0) G`` with the Gram matrix ``A = X X^T`` (because
``G^T A0 G = Q^T Q = I`` at every point), and the St. Venant-Kirchhoff energy
``U = 1/2 int eps : D : eps dV`` is exactly quadratic in ``A``.  The volume integral
collapses, once per mesh, into a constant tensor ``C`` (9^4 numbers an element, made exactly
symmetric in (I, J), (K, L) and the pair swap):

    C_IJKL = 1/4 int G_Ik G_Jl D_klmn G_Km G_Ln dV,       U = 1/2 (A - A0) : C : (A - A0)   (E5)
    S_hat  = C : (A - A0)                 (9 x 9, = dU/dA)
    f_int  = 2 S_hat X                    (9 x 3)
    K      = 2 S_hat (x) I3 + 4 X^T C X   (27 x 27)                                     (E6)

the precomputation of Garcia-Vallejo et al. (2004) used by ``ancf3243.py`` (and Chrono's
"Pre-Integration" method, after Liu, Tian & Hu 2011).  ``A`` is formed from the element's
vectors with its start node's position subtracted from its three positions (exact, since
``C`` annihilates a common translation; it removes the round-off of large ``r . r`` terms,
see ``_shifted``).

Quadrature (straight reference; for a curved one ``G`` is rational and no rule is exact, the
same rules are used), per integrand:

* stiffness ``C``: ``dN/dx`` is linear in xi and affine in (y, z), ``dN/dy, dN/dz`` are
  quadratic in xi and constant across the section, so ``G G G G`` has degree 8 in xi and
  total degree 4 in (y, z): 5 Gauss-Legendre points along the axis (degree 9) times the
  section's degree-4 rule (``Section.quadrature(4)``: 3 x 3 Gauss on a rectangle, 3 radii x
  5 angles on a disk or annulus) integrate it exactly.  Its linearisation at a straight
  reference (``B^T D B``) has degree 4 in xi and 2 across.
* mass and gravity: ``N N^T det J0`` has degree 4 + 5 = 9 in xi and 2 + 1 = 3 across (det
  J0 is quintic in xi and affine in (y, z) for a curved reference): 5 points times the
  section's degree-3 rule, exact for straight and curved references alike.

Locking and the integration schemes (``integration=``), each a sum of constant tensors
``C = sum C(D_part, axial rule, section rule)`` (``integration_terms``):

* Poisson locking: linear section fields cannot represent the contraction
  ``eps_11 = eps_22 = -nu kappa z`` of a bent beam, so fully integrated ``D`` stiffens
  bending by ``(1 - nu) / ((1 + nu)(1 - 2 nu))`` (1.346 at nu = 0.3).  Remedy of NGG's
  "enhanced continuum mechanics" approach, the one Chrono's 3333 uses
  (``ChMaterialBeamANCF::Calc_D0_Dv``; ``NIP_D0``/``NIP_Dv`` in the element): ``D = D0 + Dv``
  with the Poisson-free ``D0 = diag(E, E, E, G, G, G)`` (Voigt, engineering shear)
  integrated over the volume and the Poisson coupling ``Dv = D - D0`` (normal-normal block
  only) on the beam axis only, ``A int_0^l (...)(xi, 0, 0) dx``, where bending strains
  vanish.
* Transverse shear locking: with exact integration the quadratic element's
  ``gamma = w' - theta`` constraint forces a linear rotation, i.e. constant curvature per
  element, once ``l_e / h`` is large (measured: L/h = 300, tip load, clamp strain error
  -1/(2 n), first order).  Membrane locking: ``u' + w'^2 / 2`` cannot vanish pointwise, so
  large deflections of slender elements are too stiff (Mattiasson at L/h = 100: 1 % at 16
  elements).  The classical remedy is selective reduced integration: the axial and
  transverse-shear strain energy (``eps_00``, ``eps_01``, ``eps_02``) and the on-axis Poisson
  coupling with 2 Gauss points along the axis (exact for the linear curvature, shear and
  torsion rate the element can represent), the section stretches and in-section shear
  (``eps_11``, ``eps_22``, ``eps_12``) exact, so no zero-energy mode appears (tested: a
  free element has exactly 6 zero modes under every scheme).

Schemes: ``"reduced"`` (the default, recommended): D0's axial and transverse-shear part 2 x
degree 4, the rest of D0 5 x degree 4, Dv 2 points on the axis.  ``"poisson_split"``:
Chrono's remedy with the exact rule (D0 5 x degree 4, Dv 5 on the axis).
``"reduced_shear"``: as poisson_split with only the transverse shear at 2 points (removes
shear locking, not membrane locking).  ``"full"``: the whole D at 5 x degree 4 (Poisson
locking; identical to poisson_split for nu = 0).  ``"chrono"``: Chrono's rule verbatim
(``NP = 3``, ``NT = 2``: D0 at 3 x degree 3, i.e. 2 x 2 on a rectangle, Dv 3 on the axis),
exact for the linearised stiffness only; since ``C`` is precomputed the exact rule costs
nothing at run time, so it is there for comparison.  Measured tables: NOTES.md.

Structural damping is Kelvin-Voigt on the strain rate, ``S_d = tau D eps_dot``
(``eps_dot = 1/2 G^T A_dot G``, ``A_dot = V X^T + X V^T``), integrated with the same scheme;
at small strain it is stiffness-proportional Rayleigh damping with modal ratio
``tau omega / 2``, as in ``ancf3243``.

Strain is reported in each point's local orthonormal material frame (the Q of ``J0 = Q R``):
axis 0 along the reference tangent, 1 the width direction (Gram-Schmidt of ``r0_y``), 2 the
height direction, so ``eps_00`` is the axial strain of the fibre.
"""

import numpy as np

from cable_sim.mechanics.elements._ancf3333_terms import (
    _BLOCK,
    DEFAULT_INTEGRATION,
    INTEGRATION_SCHEMES,
    N_AXIAL_MASS,
    N_AXIAL_REDUCED,
    NV,
    SECTION_DEGREE_MASS,
    _component_mask,
    _local_gradients,
    _shifted,
    integration_terms,
    shape_functions,
)
from cable_sim.mechanics.elements._ancf3333_ends import end_strain_operator
from cable_sim.mechanics.elements.base import ForceKernel, compiled_kernels
from cable_sim.mechanics.elements.registry import KERNEL_IDS


class ANCF3333:
    """A mesh of three-node ANCF 3333 beam elements (one or several chains).

    Parameters
    ----------
    ref_nodes : ndarray, shape (n_nodes, 3, 3)
        Reference (stress-free) nodal vectors ``r`` (m), ``r_y``, ``r_z`` (-), world frame.
    connectivity : ndarray of int, shape (n_elements, 3)
        (start, middle, end) node of every element; the middle node sits at mid-length of the
        reference arc (``node_fractions``).  No element across a chain break.
    lengths : ndarray, shape (n_elements,)
        Reference arc lengths, m (the element coordinate is x = length * xi).
    section : Section
        Any object with ``quadrature(degree) -> (y, z, w)`` and ``area``.
    material : Material
        ``youngs_modulus``, ``shear_modulus``, ``density`` and ``lame()``.
    damping : float
        Kelvin-Voigt retardation time tau, s.
    kernels : {"numba", "numpy"}
    integration : {"default", "reduced", "poisson_split", "reduced_shear", "full", "chrono"}
        See the module docstring; "default" is "reduced".
    """

    kind = "ancf3333"
    vectors = ("r", "r_y", "r_z")
    nodes_per_element = 3
    torsion = True
    constraint_kinds = frozenset({"position", "section", "full"})

    @staticmethod
    def node_fractions(n_elements):
        """Arc-length fractions of a chain's ``2 n_elements + 1`` nodes, shape (n_nodes,)."""
        return np.linspace(0.0, 1.0, 2 * int(n_elements) + 1)

    @staticmethod
    def reference_vectors(p, t, n1, n2):
        """Nodal vectors (n_nodes, 3, 3) = (r, r_y, r_z) of a stress-free reference.

        ``p`` (n_nodes, 3) centre-line points, ``n1``, ``n2`` the section's unit width and
        height directions (world frame); the tangent ``t`` is not a coordinate of this
        element (it is interpolated from the positions) and is unused.
        """
        return np.stack([np.asarray(p, float), np.asarray(n1, float),
                         np.asarray(n2, float)], axis=1)

    def __init__(self, ref_nodes, connectivity, lengths, section, material, damping=0.0,
                 kernels="numba", integration="default"):
        self.ref_nodes = np.asarray(ref_nodes, float)
        if self.ref_nodes.ndim != 3 or self.ref_nodes.shape[1:] != (3, 3):
            raise ValueError(f"ref_nodes must have shape (n_nodes, 3, 3), "
                             f"got {self.ref_nodes.shape}")
        self.connectivity = np.ascontiguousarray(connectivity, dtype=np.int64)
        self.lengths = np.asarray(lengths, float)
        self.n_nodes = len(self.ref_nodes)
        self.n_elements = ne = len(self.lengths)
        if self.connectivity.shape != (ne, 3):
            raise ValueError(f"connectivity must have shape ({ne}, 3), "
                             f"got {self.connectivity.shape}")
        if ne == 0 or self.connectivity.min() < 0 or self.connectivity.max() >= self.n_nodes:
            raise ValueError("connectivity refers to nodes outside ref_nodes (or is empty)")
        if np.any(~(self.lengths > 0)):
            raise ValueError("element lengths must be positive")
        if kernels not in ("numba", "numpy"):
            raise ValueError(f"kernels must be 'numba' or 'numpy', got {kernels!r}")
        nb = compiled_kernels("_ancf3333_numba", kernels)
        self.kernels = "numba" if nb is not None else "numpy"
        self.section, self.material = section, material
        self.damping = float(damping)
        if integration == "default":
            integration = DEFAULT_INTEGRATION
        if integration not in INTEGRATION_SCHEMES:
            raise ValueError(f"unknown integration scheme {integration!r}; "
                             f"expected 'default' or one of {INTEGRATION_SCHEMES}")
        self.integration = integration
        self.coords_per_node = 3 * len(self.vectors)
        self.n = self.coords_per_node * self.n_nodes
        self.element_dofs = (9 * self.connectivity[:, :, None]
                             + np.arange(9)[None, None, :]).reshape(ne, 27)

        X0 = self.element_vectors(self.ref_nodes.reshape(-1))
        C = np.zeros((ne, NV, NV, NV, NV))
        # One constant tensor per (elasticity part, axial rule, section rule); "axis" is the
        # centroid alone carrying the area (exact to degree 1, the sections being centrally
        # symmetric): the on-axis integral of the Poisson coupling.
        axis = (np.zeros(1), np.zeros(1), np.full(1, float(section.area)))
        for D, n_axial, degree in integration_terms(integration, material):
            rule = axis if degree is None else section.quadrature(degree)
            C += self._stiffness(X0, D, n_axial, rule)
        # Strain components the energy samples at the 2 reduced axial points (strain_at).
        mask = {"reduced": [(0, 0), (0, 1), (0, 2)], "reduced_shear": [(0, 1), (0, 2)]}
        self._assumed_mask = (_component_mask(mask[integration]).astype(bool)
                              if integration in mask else None)
        # Exact symmetry (I, J), (K, L) and pair swap: removes round-off asymmetry so that K
        # is symmetric to the last bit and the numba folding over pairs is exact.
        C = (C + C.transpose(0, 2, 1, 3, 4)) * 0.5
        C = (C + C.transpose(0, 1, 2, 4, 3)) * 0.5
        C = (C + C.transpose(0, 3, 4, 1, 2)) * 0.5
        self.mass, self.unit_load = self._mass(X0, N_AXIAL_MASS,
                                               section.quadrature(SECTION_DEGREE_MASS))
        self._C = np.ascontiguousarray(C.reshape(ne, 81, 81))
        # With C symmetric in its last pair, P[e, K, (I, J, L)] = C[e, K, I, J, L] serves the
        # Jacobian product T = X^T P directly (see jacobians()).
        self._P = self._C.reshape(ne, NV, 729)
        X0s = _shifted(X0)
        self._A0 = np.einsum("eia,eja->eij", X0s, X0s).reshape(ne, 81)
        # S_hat(A) = C : (A - A0): the reference is stress free however curved.
        self._S0 = np.ascontiguousarray((self._C @ self._A0[:, :, None]).reshape(ne, NV, NV))

        self.kernel = None
        if nb is not None:   # folded tensors of the compiled kernels (see _ancf3333_numba)
            self._Cs = nb.symmetric_tensor(C)            # (ne, 45, 45)
            self._Ps = nb.jacobian_tensor(C)             # (ne, 9, 9, 45)
            self.kernel = ForceKernel(KERNEL_IDS[self.kind],
                                      *nb.kernel_arrays(self._Cs, self._S0, self.element_dofs))

    # --- precomputation -------------------------------------------------------------
    def _points(self, X0, n_axial, rule, block):
        """Shape functions, local gradients and dV weights at every point of a block.

        Returns
        -------
        N : (nb, g, 9); G : (nb, g, 9, 3); W : (nb, g) with g = n_axial * len(rule weights).
        """
        xa, wa = np.polynomial.legendre.leggauss(n_axial)
        xa, wa = 0.5 * (xa + 1.0), 0.5 * wa
        ys, zs, ws = (np.asarray(a, float) for a in rule)
        xi = np.repeat(xa, len(ws))
        y, z = np.tile(ys, n_axial), np.tile(zs, n_axial)
        w = np.repeat(wa, len(ws)) * np.tile(ws, n_axial)      # (g,) sums to the area
        nb, g = len(block), len(w)
        l = self.lengths[block]
        N, dN = shape_functions(np.tile(xi, nb), np.tile(y, nb), np.tile(z, nb),
                                np.repeat(l, g))
        N, dN = N.reshape(nb, g, NV), dN.reshape(nb, g, NV, 3)
        J0 = np.einsum("eia,egik->egak", X0[block], dN)          # dr0/d(x,y,z), (nb, g, 3, 3)
        detJ = np.linalg.det(J0)
        if np.any(detJ <= 0):
            raise ValueError("reference configuration is inverted or degenerate "
                             "(det of the reference gradient <= 0 at a Gauss point)")
        G = _local_gradients(dN, J0)
        return N, G, w[None, :] * detJ * l[:, None]

    def _stiffness(self, X0, D, n_axial, rule):
        """``C`` (ne, 9, 9, 9, 9) for the elasticity tensor ``D`` (3, 3, 3, 3) and the rule."""
        ne = self.n_elements
        C = np.empty((ne, 81, 81))
        D9 = D.reshape(9, 9)
        for start in range(0, ne, _BLOCK):        # element blocks bound the memory only
            block = np.arange(start, min(start + _BLOCK, ne))
            _, G, W = self._points(X0, n_axial, rule, block)
            nb, g = W.shape
            # Y[e, g, (I, J), (k, l)] = G_Ik G_Jl: the strain eps_kl = 1/2 Y : (A - A0).
            Y = np.einsum("egik,egjl->egijkl", G, G).reshape(nb, g, 81, 9)
            H = (Y @ D9) * W[:, :, None, None]
            # C = 1/4 sum_g W Y D Y^T, as one batched (81 x 9g) @ (9g x 81) product.
            Yt = Y.transpose(0, 2, 1, 3).reshape(nb, 81, 9 * g)
            Ht = H.transpose(0, 1, 3, 2).reshape(nb, 9 * g, 81)
            C[block] = 0.25 * (Yt @ Ht)
        return C.reshape(ne, NV, NV, NV, NV)

    def _mass(self, X0, n_axial, rule):
        """Scalar consistent mass (ne, 9, 9) and unit load int rho N dV (ne, 9)."""
        rho = self.material.density
        N, _, W = self._points(X0, n_axial, rule, np.arange(self.n_elements))
        return (rho * np.einsum("eg,egi,egj->eij", W, N, N),
                rho * np.einsum("eg,egi->ei", W, N))

    # --- run time ---------------------------------------------------------------------
    def element_vectors(self, q):
        """Element nodal vectors from the mesh coordinates.

        Parameters
        ----------
        q : ndarray, shape (n,) = (9 * n_nodes,)

        Returns
        -------
        X : ndarray, shape (n_elements, 9, 3)
        """
        return np.asarray(q, float).reshape(-1, 3, 3)[self.connectivity].reshape(-1, NV, 3)

    def stress_resultant(self, X, V=None):
        """``S_hat = dU/dA`` (elastic) and its Kelvin-Voigt counterpart, shape (ne, 9, 9)."""
        ne = self.n_elements
        X = _shifted(X)
        A = X @ np.swapaxes(X, 1, 2)
        S = (self._C @ A.reshape(ne, 81, 1)).reshape(ne, NV, NV) - self._S0
        if V is None or self.damping == 0.0:
            return S, None
        Adot = V @ np.swapaxes(X, 1, 2)
        Adot = (Adot + np.swapaxes(Adot, 1, 2)).reshape(ne, 81, 1)
        return S, self.damping * (self._C @ Adot).reshape(ne, NV, NV)

    def forces(self, X, V=None):
        """Internal elastic plus damping force, shape (ne, 9, 3) (opposes deformation)."""
        S, Sd = self.stress_resultant(X, V)
        return 2.0 * (S if Sd is None else S + Sd) @ _shifted(X)

    def jacobians(self, X, V=None):
        """Internal force and its derivatives with respect to coordinates and velocities.

        Parameters
        ----------
        X, V : ndarray, shape (ne, 9, 3)
            Element nodal vectors and their rates (V may be None).

        Returns
        -------
        f : ndarray, shape (ne, 9, 3)
        K : ndarray, shape (ne, 27, 27)
            ``d f / d q_e`` (element dof order: nodal vector, then component).
        Cd : ndarray, shape (ne, 27, 27) or None
            ``d f / d q_e_dot``; None without damping.
        """
        ne = self.n_elements
        S, Sd = self.stress_resultant(X, V)
        X = _shifted(X)
        # T[e, a, I, J, L] = sum_K X[e, K, a] C[e, K, I, J, L]; the material part is
        # K[(I, a), (J, b)] = 4 sum_L T[a, I, J, L] X[L, b] (C symmetric in its last pair).
        T = (np.swapaxes(X, 1, 2) @ self._P).reshape(ne, 243, NV)
        Kmat = 4.0 * (T @ X).reshape(ne, 3, NV, NV, 3).transpose(0, 2, 1, 3, 4)
        eye = np.eye(3)
        Stot = S if Sd is None else S + Sd
        K = Kmat + 2.0 * Stot[:, :, None, :, None] * eye[None, None, :, None, :]
        Cd = None
        if Sd is not None:
            tau = self.damping
            # d(2 Sd X)/dX through A_dot = V X^T + X V^T.
            K = K + 4.0 * tau * (T @ V).reshape(ne, 3, NV, NV, 3).transpose(0, 2, 1, 3, 4)
            Cd = (tau * Kmat).reshape(ne, 27, 27)
        return 2.0 * Stot @ X, K.reshape(ne, 27, 27), Cd

    def scatter(self, fe):
        """Sum element vectors (ne, 9, 3) into the global vector (n,), no element loop."""
        out = np.zeros((self.n_nodes, 9))
        # add.at accumulates repeated indices (the shared end nodes) correctly.
        np.add.at(out, self.connectivity, np.asarray(fe).reshape(-1, 3, 9))
        return out.reshape(-1)

    def global_forces(self, q, v=None):
        """Internal force of the whole mesh, shape (n,)."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf3333_numba as nb
            tau = self.damping if v is not None else 0.0
            return nb.global_forces(q, q if v is None else v, self._Cs, self._S0, tau,
                                     self.element_dofs)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        return self.scatter(self.forces(X, V))

    def global_jacobians(self, q, v=None):
        """Internal force (n,), element Jacobians (ne, 27, 27) w.r.t. q and v (or None)."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf3333_numba as nb
            tau = self.damping if v is not None else 0.0
            f, K, Cd = nb.global_jacobians(q, q if v is None else v, self._Cs, self._Ps,
                                            self._S0, tau, self.element_dofs)
            return f, K, (Cd if tau != 0.0 else None)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        f, K, Cd = self.jacobians(X, V)
        return self.scatter(f), K, Cd

    def strain_energy(self, X):
        """Elastic strain energy of every element, J, shape (ne,)."""
        ne = self.n_elements
        X = _shifted(X)
        dA = (X @ np.swapaxes(X, 1, 2)).reshape(ne, 81) - self._A0
        return 0.5 * np.einsum("ea,eab,eb->e", dA, self._C, dA)

    # --- outputs ----------------------------------------------------------------------
    def point_gradients(self, element, xi, y, z):
        """``G = dN R^-1`` at material points (constant in time), shape (n, 9, 3)."""
        element = np.atleast_1d(np.asarray(element, np.int64))
        xi, y, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                         for a in (xi, y, z)))
        element = np.broadcast_to(element, xi.shape)
        _, dN = shape_functions(xi, y, z, self.lengths[element])
        X0 = self.element_vectors(self.ref_nodes.reshape(-1))[element]
        J0 = np.einsum("nia,nik->nak", X0, dN)
        return _local_gradients(dN, J0)

    def strain_at(self, X, element, xi, y, z, assumed=True):
        """Green-Lagrange strain tensor at material points, local material frame.

        Parameters
        ----------
        X : ndarray, shape (n_elements, 9, 3)
        element : ndarray of int, shape (n,)
        xi, y, z : ndarray, shape (n,)
            xi in [0, 1] along the element, y, z section offsets in m.
        assumed : bool
            Under "reduced" ("reduced_shear") integration the strain the energy sees is,
            for the components integrated with 2 axial points (eps_00, eps_01, eps_02;
            only eps_01, eps_02), their linear interpolant in xi through the values at the
            two Gauss points ``xi_g = 1/2 -+ 1/(2 sqrt 3)`` of the same fibre: 2-point Gauss
            integrates the square of that interpolant exactly, so the reduced integration
            *is* this assumed-strain element.  That interpolant is returned for those
            components (default): it filters the parasitic quadratic membrane and shear
            strain that the energy does not see, which pointwise would pollute the strain
            at element ends (the clamp: +21 % at P L^2/EI = 1 with 8 elements at L/h = 100,
            against 1e-4 for the assumed strain; NOTES.md).  ``False``: the pointwise
            Green-Lagrange strain of the position field.  Other schemes: pointwise always.

        Returns
        -------
        eps : ndarray, shape (n, 3, 3)
            Axis 0 along the reference tangent, 1 the width (y), 2 the height (z) of the
            point's reference frame (QR of J0; the assumed components: the Gauss points').
        """
        return self.strain_operator(element, xi, y, z, assumed=assumed)(X)

    def strain_operator(self, element, xi, y, z, assumed=True):
        """Callable ``X (..., ne, 9, 3) -> eps (..., n, 3, 3)`` equal to ``strain_at`` (leading
        dims broadcast), the gradients at the points and their fibres' Gauss points kept."""
        element = np.atleast_1d(np.asarray(element, np.int64))
        xi, y, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                         for a in (xi, y, z)))
        element = np.broadcast_to(element, xi.shape)
        G = self.point_gradients(element, xi, y, z)
        eye = np.eye(3)
        mask = self._assumed_mask if assumed else None
        if mask is None:
            def strain(X):
                F = np.einsum("...nia,nik->...nak", _shifted(X)[..., element, :, :], G)
                return 0.5 * (np.swapaxes(F, -1, -2) @ F - eye)

            return strain
        # Gradients at the point and at its fibre's two Gauss points, stacked (3, n, 9, 3).
        xg = np.polynomial.legendre.leggauss(N_AXIAL_REDUCED)[0] * 0.5 + 0.5
        n = len(xi)
        Gg = self.point_gradients(np.tile(element, 2), np.repeat(xg, n), np.tile(y, 2),
                                  np.tile(z, 2)).reshape(2, n, NV, 3)
        Gall = np.concatenate([G[None], Gg])
        # Linear interpolation weights of the two Gauss-point values at xi, (2, n).
        wg = np.stack([(xg[1] - xi) / (xg[1] - xg[0]), (xi - xg[0]) / (xg[1] - xg[0])])

        def strain(X):
            F = np.einsum("...nia,pnik->...pnak", _shifted(X)[..., element, :, :], Gall)
            eps = 0.5 * (np.swapaxes(F, -1, -2) @ F - eye)          # (..., 3, n, 3, 3)
            lin = np.einsum("pn,...pnkl->...nkl", wg, eps[..., 1:, :, :, :])
            return np.where(mask, lin, eps[..., 0, :, :, :])

        return strain

    def end_strain_operator(self, element, end, y, z):
        """``(X, R, V) -> eps`` at held chain ends from the support's reaction ``R`` on the
        node's ``(r, r_y, r_z)`` (``_ancf3333_ends``)."""
        return end_strain_operator(self, element, end, y, z)

    def positions_at(self, X, element, xi, y=0.0, z=0.0):
        """World positions of material points, shape (..., n, 3) for ``X`` (..., E, k, 3)."""
        element = np.atleast_1d(np.asarray(element, np.int64))
        xi, y, z = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                         for a in (xi, y, z)))
        element = np.broadcast_to(element, xi.shape)
        N, _ = shape_functions(xi, y, z, self.lengths[element])
        return np.einsum("ni,...nia->...na", N, X[..., element, :, :])

    def section_frames_at(self, X, element, xi):
        """Orthonormal section frames on the centre line, shape (n, 3, 3), world frame.

        Columns: unit tangent ``r_x / |r_x|``, the width direction (``r_y`` made orthogonal
        to the tangent, Gram-Schmidt) and their cross product (the height direction).  The
        section gradients ``r_y, r_z`` themselves are neither unit nor orthogonal to the
        tangent under shear, stretch or section distortion; this is the frame of the QR of
        ``[r_x, r_y, r_z]``, the one ``strain_at`` uses in the reference.
        """
        element = np.atleast_1d(np.asarray(element, np.int64))
        xi = np.atleast_1d(np.asarray(xi, float))
        element = np.broadcast_to(element, xi.shape)
        zero = np.zeros_like(xi)
        _, dN = shape_functions(xi, zero, zero, self.lengths[element])
        # X may carry leading (state) dimensions: (..., E, k, 3) -> frames (..., n, 3, 3)
        F = np.einsum("...nia,nik->...nak", X[..., element, :, :], dN)  # columns r_x, r_y, r_z
        t = F[..., 0] / np.linalg.norm(F[..., 0], axis=-1, keepdims=True)
        w = F[..., 1] - np.einsum("...a,...a->...", F[..., 1], t)[..., None] * t
        w = w / np.linalg.norm(w, axis=-1, keepdims=True)
        return np.stack([t, w, np.cross(t, w)], axis=-1)
