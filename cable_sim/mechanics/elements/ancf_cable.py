"""Gradient-deficient 3-D ANCF cable element, "ancf_cable".

Gerstmayr & Shabana (2006), "Analysis of thin beams and cables using the absolute nodal
co-ordinate formulation", Nonlinear Dyn. 45: 109-130 (the element of Exudyn's
ObjectANCFCable / ANCFCable2D and Chrono's ChElementCableANCF).  Two nodes, each carrying the
position ``r`` and the axial gradient ``r_x`` (6 coordinates a node, 12 an element).  The
centre line is the cubic Hermite curve ``r(x) = S(x) e`` (NOTES.md, Eq. N1),

    N = [H1, l H2, H3, l H4],  H1 = 1 - 3 xi^2 + 2 xi^3, H2 = xi - 2 xi^2 + xi^3,
                               H3 = 3 xi^2 - 2 xi^3,     H4 = xi^3 - xi^2,   xi = x / l,

``x`` the reference arc length inside the element, ``l`` its reference length.  Primes are
d/dx: ``a = r' = N' X``, ``b = r'' = N'' X`` with ``X`` (4, 3) the element's nodal vectors
``[r_A, r_x_A, r_B, r_x_B]``.

Strain measures (the structural-mechanics, "elastic line" measures: axial strain and
curvature of the centre line, Eqs. N2-N4; written against the reference curve so that any
curved reference is stress free):

* axial strain  ``eps0 = g / g0 - 1``,  ``g = |r'|``, ``g0 = |r0'|`` (engineering strain of the
  centre-line fibre; Exudyn's ``|r'| - 1`` for an arc-length parametrised reference);
* curvature vector per unit reference arc length ``s0`` (``ds0 = g0 dx``)
  ``k = dt/ds0 = P r'' / (g g0)``, ``t = r'/g``, ``P = I - t t^T``; ``|k| = |r' x r''| / (g^2 g0)``
  is Exudyn's material curvature ``|r' x r''| / |r'|^2`` (Chrono's ``|r' x r''| / |r'|^3`` differs
  by the stretch ``g``, a relative ``O(eps0)`` difference);
* section frame (no twist coordinate): at a material point, ``(e1, e2)`` is the minimal
  rotation (parallel transport along the great circle) of the reference section directions
  ``(n1, n2)`` at that same material point from the reference tangent ``t0`` onto the current
  tangent ``t``:  ``e_i = n_i - (t . n_i) / (1 + t0 . t) (t0 + t)``.  It is undefined where the
  tangent has turned by exactly 180 degrees (``t = -t0``).  ``n1`` is the section's width (y)
  direction, ``n2 = t0 x n1`` its height (z) direction.  Inside an element the reference
  ``n1`` is the minimal rotation of the width direction given at the element's first node onto
  the reference tangent (exact for planar references: ``n1`` or ``n2`` normal to the plane).
* bending strains ``kappa_i = k . e_i`` (``i = 1``: along the width, bending about z, stiffness
  ``E Iz``; ``i = 2``: along the height, bending about y, ``E Iy``) and their reference values
  ``kappa0_i = k0 . n_i``.

Elastic energy (Eq. N5; the paper's, with the two bending stiffnesses)

    U = 1/2 int [ EA eps0^2 + E Iz (kappa_1 - kappa0_1)^2 + E Iy (kappa_2 - kappa0_2)^2 ] ds0.

Where the section is isotropic in bending (``Iy == Iz``: circle, annulus, square) and the
element's reference is straight, the bending energy is ``1/2 E I |k|^2``, which needs no frame:
these "frame-free" elements never evaluate the section frame (they stay regular through a
180-degree fold); the others ("framed": curved reference or ``Iy != Iz``) use the formula
above.  Both give identical energies wherever both are defined.

Fibre strain (``strain_at``): ``eps = eps0 - (kappa_1 - kappa0_1) y - (kappa_2 - kappa0_2) z``
for the fibre at section offsets ``(y, z)``, i.e. ``eps0 - (k - k0~) . d`` with
``d = y e1 + z e2`` (positive ``k . d``: the fibre lies towards the centre of curvature and is
shortened).

Kelvin-Voigt damping with retardation time ``tau`` on both strain measures: the axial
resultant is ``EA (eps0 + tau d/dt eps0)``; framed elements use
``E I_i (kappa_i - kappa0_i + tau d/dt kappa_i)``; frame-free elements use the curvature rate
seen by an observer whose section frame follows the tangent without spinning about it,
``P dk/dt`` (dissipation ``1/2 tau E I |P dk/dt|^2``; equal to the framed rate to first order near
the reference, and regular everywhere).  Rigid translations dissipate nothing, nor does the
axial term under any rigid motion; the bending term dissipates under a rigid rotation of a
bent cable through the part the section frame cannot follow (the rotation about the tangent,
which no centre-line element sees; NOTES.md, section 7).

Quadrature along the axis: reduced rules that avoid membrane locking, described (with the
measurements behind them) in ``_cable_terms``.

Coordinates: node ``k`` owns ``q[6k : 6k + 6] = (r, r_x)``; element dof order
``(r_A, r_x_A, r_B, r_x_B)``, each 3 world components.
"""

import numpy as np

from cable_sim.mechanics.elements._cable_terms import (
    DEFAULT_SCHEME, N_MASS, SCHEMES, _dot, _gauss, _k_jacobian, _s, axial_terms,
    bending_framed, bending_iso, curvature_components, hermite, minimal_rotation,
    section_directions, union_rule)
from cable_sim.mechanics.elements import _ancf_cable_numba_layout as _layout
from cable_sim.mechanics.elements.base import ForceKernel, compiled_kernels
from cable_sim.mechanics.elements.registry import KERNEL_IDS


# --- the element --------------------------------------------------------------------------

class ANCFCable:
    """A mesh of gradient-deficient ANCF cable elements (see the module docstring).

    Parameters
    ----------
    ref_nodes : ndarray, shape (n_nodes, 2, 3)
        Stress-free reference nodal vectors ``(r, r_x)``, world frame (``r_x`` the unit
        tangent for an arc-length parametrised reference).
    connectivity : ndarray of int, shape (n_elements, 2)
        Node indices of every element; several chains allowed.
    lengths : ndarray, shape (n_elements,)
        Reference arc lengths, m.
    section : object with ``area``, ``Iy``, ``Iz`` (m^2, m^4)
    material : object with ``youngs_modulus`` (Pa) and ``density`` (kg/m^3)
    damping : float
        Kelvin-Voigt retardation time ``tau``, s, on the axial and curvature rates.
    kernels : {"numba", "numpy"}
    integration : str
        A key of ``SCHEMES`` or ``"default"`` (``"reduced"``).
    width_directions : ndarray, shape (n_nodes, 3), optional
        The section's width (y) direction at the nodes, world frame (made perpendicular to
        ``r_x``).  Only the element's first node is read.  Default: world y made
        perpendicular to the tangent (world z where the tangent is within 1e-6 of y).
        This is an extension of the contract: ``ref_nodes`` carries no section direction.
    """

    kind = "ancf_cable"
    vectors = ("r", "r_x")
    nodes_per_element = 2
    torsion = False
    constraint_kinds = frozenset({"position", "tangent", "full"})
    coords_per_node = 6

    # --- contract helpers -----------------------------------------------------------------
    @staticmethod
    def node_fractions(n_elements):
        """Arc-length fractions of a chain's nodes, shape (n_elements + 1,)."""
        return np.linspace(0.0, 1.0, int(n_elements) + 1)

    @staticmethod
    def reference_vectors(p, t, n1=None, n2=None):
        """Nodal vectors (n_nodes, 2, 3) ``(r, r_x) = (p, t)``; ``n1``, ``n2`` are not nodal
        vectors of this element (pass ``n1`` as ``width_directions`` to the constructor)."""
        p, t = np.asarray(p, float), np.asarray(t, float)
        return np.stack([p, t / np.linalg.norm(t, axis=-1, keepdims=True)], axis=1)

    def __init__(self, ref_nodes, connectivity, lengths, section, material, damping=0.0,
                 kernels="numba", integration="default", width_directions=None):
        self.ref_nodes = np.ascontiguousarray(ref_nodes, float)
        if self.ref_nodes.ndim != 3 or self.ref_nodes.shape[1:] != (2, 3):
            raise ValueError("ref_nodes must have shape (n_nodes, 2, 3): (r, r_x) per node")
        self.connectivity = np.ascontiguousarray(connectivity, np.int64).reshape(-1, 2)
        self.lengths = np.ascontiguousarray(lengths, float).reshape(-1)
        if len(self.lengths) != len(self.connectivity) or np.any(self.lengths <= 0):
            raise ValueError("lengths: one positive length per element")
        self.n_nodes = len(self.ref_nodes)
        self.n_elements = ne = len(self.connectivity)
        self.n = 6 * self.n_nodes
        self.element_dofs = (6 * self.connectivity[:, :, None]
                             + np.arange(6)[None, None, :]).reshape(ne, 12)
        #: kept for the strain/stress evaluation (``section.contains``, ``material.lame``)
        self.section, self.material = section, material
        self._frame_data = {}  # section_frames_at's reference data by (elements, xi)
        E = float(material.youngs_modulus)
        self.EA = E * float(section.area)
        #: bending stiffnesses of the components along (e1, e2) = (width, height)
        self.C = np.array([E * float(section.Iz), E * float(section.Iy)])
        self.rhoA = float(material.density) * float(section.area)
        self.damping = float(damping)
        self.integration = DEFAULT_SCHEME if integration == "default" else integration
        if self.integration not in SCHEMES:
            raise ValueError(f"unknown integration {integration!r}; one of {sorted(SCHEMES)}")
        if kernels not in ("numba", "numpy"):
            raise ValueError("kernels must be 'numba' or 'numpy'")
        nb = compiled_kernels("_ancf_cable_numba", kernels)
        self.kernels = "numba" if nb is not None else "numpy"

        # reference width direction at each element's first node, perpendicular to r_x
        tA = self.ref_nodes[self.connectivity[:, 0], 1]
        tA = tA / np.linalg.norm(tA, axis=-1, keepdims=True)
        if width_directions is None:
            y = np.broadcast_to([0.0, 1.0, 0.0], tA.shape)
            alt = np.broadcast_to([0.0, 0.0, 1.0], tA.shape)
            ny = y - _dot(y, tA)[:, None] * tA
            near = np.linalg.norm(ny, axis=-1) < 1e-6
            ny[near] = (alt - _dot(alt, tA)[:, None] * tA)[near]
        else:
            w = np.asarray(width_directions, float)[self.connectivity[:, 0]]
            ny = w - _dot(w, tA)[:, None] * tA
            if np.any(np.linalg.norm(ny, axis=-1) < 1e-9):
                raise ValueError("a width direction is parallel to the cable tangent")
        self._n1A = ny / np.linalg.norm(ny, axis=-1, keepdims=True)

        # integration points: union of the axial and bending rules
        xi, wA, wB = union_rule(*SCHEMES[self.integration])
        self._xi = xi
        ng = len(xi)
        el = np.repeat(np.arange(ne), ng)
        pd = self._point_data(el, np.tile(xi, ne))
        sh = (ne, ng)
        self._D = np.ascontiguousarray(np.stack([pd["dN"], pd["ddN"]], 1).reshape(ne, ng, 2, 4))
        self._g0 = pd["g0"].reshape(sh)
        self._t0 = pd["t0"].reshape(sh + (3,))
        self._n1 = pd["n1"].reshape(sh + (3,))
        self._n2 = pd["n2"].reshape(sh + (3,))
        self._k0 = pd["k0"].reshape(sh + (2,))
        lg = self.lengths[:, None] * self._g0          # ds0 = g0 l dxi
        self._wA = wA[None, :] * lg
        self._wB = wB[None, :] * lg
        straight = np.max(np.abs(self._k0), axis=(1, 2)) * self.lengths <= 1e-10
        self.framed = ~straight | (self.C[0] != self.C[1])
        # exact zeros where the reference is straight: those elements are frame-free
        self._k0[~self.framed] = 0.0

        # consistent mass and gravity, 5 Gauss points (module docstring)
        xm, wm = _gauss(N_MASS)
        pm = self._point_data(np.repeat(np.arange(ne), N_MASS), np.tile(xm, ne))
        Nm = pm["N"].reshape(ne, N_MASS, 4)
        wgt = self.rhoA * wm[None, :] * self.lengths[:, None] * pm["g0"].reshape(ne, N_MASS)
        self.mass = np.einsum("eg,egi,egj->eij", wgt, Nm, Nm)
        self.unit_load = np.einsum("eg,egi->ei", wgt, Nm)

        self.kernel = None
        if nb is not None:
            pk = _layout.pack(self._D, self._wA, self._wB, self._g0, self._t0, self._n1,
                          self._n2, self._k0, self.framed)
            self._data = _layout.kernel_arrays(self.element_dofs, pk, self.EA, float(self.C[0]),
                                           float(self.C[1]))
            self.kernel = ForceKernel(KERNEL_IDS[self.kind], *self._data)

    # --- precomputation ---------------------------------------------------------------------
    def _point_data(self, element, xi):
        """Shape functions and reference geometry at material points (element (n,), xi (n,)).

        Returns a dict of arrays: ``N, dN, ddN`` (n, 4); ``g0`` (n,); ``t0, n1, n2`` (n, 3)
        reference tangent and section directions; ``k0`` (n, 2) reference bending strains.
        """
        element = np.asarray(element, np.int64).reshape(-1)
        xi = np.asarray(xi, float).reshape(-1)
        N, dN, ddN = hermite(xi, self.lengths[element])
        X0 = self.ref_nodes[self.connectivity[element]].reshape(-1, 4, 3)
        a0 = np.einsum("ni,nia->na", dN, X0)
        b0 = np.einsum("ni,nia->na", ddN, X0)
        g0 = np.linalg.norm(a0, axis=-1)
        if np.any(g0 <= 1e-12):
            raise ValueError("degenerate reference: zero tangent inside an element")
        t0 = a0 / g0[:, None]
        tA = X0[:, 1] / np.linalg.norm(X0[:, 1], axis=-1, keepdims=True)
        if np.any(_dot(tA, t0) < -0.5):
            raise ValueError("reference tangent turns by more than 120 degrees in an element")
        n1 = minimal_rotation(tA, t0, self._n1A[element])
        n1 = n1 / np.linalg.norm(n1, axis=-1, keepdims=True)
        n2 = np.cross(t0, n1)
        k0v = (b0 - _dot(t0, b0)[:, None] * t0) / (g0 * g0)[:, None]
        k0 = np.stack([_dot(k0v, n1), _dot(k0v, n2)], -1)
        return {"N": N, "dN": dN, "ddN": ddN, "g0": g0, "t0": t0, "n1": n1, "n2": n2, "k0": k0}

    # --- run time (numpy reference) -------------------------------------------------------
    def element_vectors(self, q):
        """q (n,) -> X (n_elements, 4, 3): ``(r_A, r_x_A, r_B, r_x_B)`` of every element."""
        return np.asarray(q, float)[self.element_dofs].reshape(-1, 4, 3)

    def _centre_line(self, X, V):
        a = np.einsum("egi,eia->ega", self._D[:, :, 0], X)
        b = np.einsum("egi,eia->ega", self._D[:, :, 1], X)
        if V is None:
            return a, b, None, None
        return (a, b, np.einsum("egi,eia->ega", self._D[:, :, 0], V),
                np.einsum("egi,eia->ega", self._D[:, :, 1], V))

    def _densities(self, X, V, jac):
        """Per-point generalized force densities (ne, ng, 2, 3), weighted, and Jacobians."""
        a, b, ad, bd = self._centre_line(X, V)
        tau = self.damping if V is not None else 0.0
        if tau == 0.0:
            ad = bd = None
        fa, Ka, Ca = axial_terms(a, ad, self._g0, self.EA, tau, jac)
        C = self.C[0]
        with np.errstate(all="ignore"):   # unselected branches may divide by zero
            f, K, Cd = bending_iso(a, b, ad, bd, self._g0, C, tau, jac)
            if np.any(self.framed):
                ff, Kf, Cf = bending_framed(a, b, ad, bd, self._g0, self._t0, self._n1,
                                            self._n2, self._k0, self.C, tau, jac)
                sel = self.framed[:, None, None, None]
                f = np.where(sel, ff, f)
                if jac:
                    sel = self.framed[:, None, None, None, None, None]
                    K = np.where(sel, Kf, K)
                    Cd = None if Cd is None else np.where(sel, Cf, Cd)
        wA, wB = self._wA[..., None], self._wB[..., None, None]
        F = wB * f
        F[..., 0, :] += wA * fa
        if not jac:
            return F, None, None
        wA, wB = _s(self._wA), self._wB[..., None, None, None, None]
        Kt = wB * K
        Kt[..., 0, :, 0, :] += wA * Ka
        Ct = None
        if Ca is not None:
            Ct = wB * Cd
            Ct[..., 0, :, 0, :] += wA * Ca
        return F, Kt, Ct

    def _assemble(self, F, K, Cd):
        fe = np.einsum("egpi,egpa->eia", self._D, F)
        if K is None:
            return fe, None, None
        ne = self.n_elements
        Ke = np.einsum("egpi,egqj,egpaqb->eiajb", self._D, self._D, K,
                       optimize=True).reshape(ne, 12, 12)
        Ce = None if Cd is None else np.einsum("egpi,egqj,egpaqb->eiajb", self._D, self._D, Cd,
                                               optimize=True).reshape(ne, 12, 12)
        return fe, Ke, Ce

    def forces(self, X, V=None):
        """Internal elastic + damping force, (ne, 4, 3) (opposes deformation)."""
        return self._assemble(*self._densities(X, V, False))[0]

    def jacobians(self, X, V=None):
        """f (ne, 4, 3), K = df/dq_e (ne, 12, 12), Cd = df/dv_e (ne, 12, 12) or None."""
        return self._assemble(*self._densities(X, V, True))

    def scatter(self, fe):
        """Sum element vectors (ne, 4, 3) into the global vector (n,), no element loop."""
        return np.bincount(self.element_dofs.ravel(), weights=np.asarray(fe).ravel(),
                           minlength=self.n)

    def global_forces(self, q, v=None):
        """Internal force of the whole mesh, (n,)."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf_cable_numba as nb
            tau = self.damping if v is not None else 0.0
            return nb.kernel_force(q, q if v is None else v, tau, *self._data)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        return self.scatter(self.forces(X, V))

    def global_jacobians(self, q, v=None):
        """f (n,), K (ne, 12, 12), Cd (ne, 12, 12) or None."""
        if self.kernels == "numba":
            from cable_sim.mechanics.elements import _ancf_cable_numba as nb
            tau = self.damping if v is not None else 0.0
            f, K, Cd = nb.kernel_jacobians(q, q if v is None else v, tau, *self._data)
            return f, K, (Cd if tau != 0.0 else None)
        X = self.element_vectors(q)
        V = None if v is None else self.element_vectors(v)
        f, K, Cd = self.jacobians(X, V)
        return self.scatter(f), K, Cd

    def strain_energy(self, X):
        """Elastic strain energy of every element, J, shape (ne,)."""
        a, b, _, _ = self._centre_line(X, None)
        g = np.linalg.norm(a, axis=-1)
        Ua = 0.5 * self.EA * (g / self._g0 - 1.0) ** 2
        with np.errstate(all="ignore"):
            k = (b - _dot(a, b)[..., None] * a / (g * g)[..., None]) / (g * self._g0)[..., None]
            Ub = 0.5 * self.C[0] * _dot(k, k)
            if np.any(self.framed):
                Uf = 0.0
                for i, n in enumerate((self._n1, self._n2)):
                    kap = curvature_components(a, b, self._g0, self._t0, n, False)[0]
                    Uf = Uf + 0.5 * self.C[i] * (kap - self._k0[..., i]) ** 2
                Ub = np.where(self.framed[:, None], Uf, Ub)
        return np.sum(self._wA * Ua + self._wB * Ub, axis=1)

    # --- outputs ----------------------------------------------------------------------------
    def strain_operator(self, element, xi, y, z):
        """Callable X (..., ne, 4, 3) -> fibre strain tensors (..., n, 3, 3) at fixed material
        points (leading dims, e.g. time, broadcast).

        ``[0, 0]`` holds ``eps0 - (kappa_1 - kappa0_1) y - (kappa_2 - kappa0_2) z`` (module
        docstring), the other components are zero (no shear or torsion in this element).
        """
        fibre = self.fibre_strain_operator(element, xi, y, z)

        def strain(X):
            e = fibre(X)
            out = np.zeros(e.shape + (3, 3))
            out[..., 0, 0] = e
            return out

        return strain

    def fibre_strain_operator(self, element, xi, y, z):
        """Callable X (..., ne, 4, 3) -> the fibre strain ``[0, 0]`` of ``strain_operator``
        (..., n) alone.  Fibres of one section station (same element and xi) share the
        centre line's stretch, curvature and section frame: computed once a station."""
        element = np.asarray(element, np.int64).reshape(-1)
        xi = np.asarray(xi, float).reshape(-1)
        y = np.broadcast_to(np.asarray(y, float), xi.shape).copy()
        z = np.broadcast_to(np.asarray(z, float), xi.shape).copy()
        stations, inv = np.unique(np.stack([element, xi], axis=1), axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        pd = self._point_data(stations[:, 0].astype(np.int64), stations[:, 1])
        D1, D2, g0, t0 = pd["dN"], pd["ddN"], pd["g0"], pd["t0"]
        n1, n2 = pd["n1"], pd["n2"]
        k0 = (pd["k0"][inv, 0] * y + pd["k0"][inv, 1] * z)
        el = stations[:, 0].astype(np.int64)

        def strain(X):
            Xe = X[..., el, :, :]                        # leading (time) dims broadcast
            a = np.einsum("ni,...nia->...na", D1, Xe)
            b = np.einsum("ni,...nia->...na", D2, Xe)
            g = np.linalg.norm(a, axis=-1)
            t = a / g[..., None]
            k = (b - _dot(t, b)[..., None] * t) / (g * g0)[..., None]
            e1, e2 = section_directions(t0, t, n1, n2)
            k1, k2 = _dot(k, e1), _dot(k, e2)               # kappa_1, kappa_2 a station
            return (g / g0)[..., inv] - 1.0 - (k1[..., inv] * y + k2[..., inv] * z - k0)

        return strain

    def strain_at(self, X, element, xi, y, z):
        """Fibre strain (n, 3, 3) at material points; see ``strain_operator``."""
        return self.strain_operator(element, xi, y, z)(X)

    def end_strain_from_reaction(self, X, element, end, R, y, z, V=None):
        """Fibre strain (n, 3, 3) at a supported element end from the support's reaction.

        The pointwise curvature at a clamp converges as h^2 (the element's curvature is the
        L2 projection of the true one on linears); the support's generalized reaction on the
        node's ``r_x``, ``R = (M a + f_int - f_ext)`` on those rows (the constraint force the
        stepper's multipliers give), is the clamp torque ``M_c = |r_x| t x R`` by equilibrium,
        exact in statics on any mesh (NOTES.md: 2 elements within 1e-4 on the swing case).
        With ``t`` the tangent and ``(e1, e2)`` the section frame at the node, the total
        bending resultants are ``E Iy (kappa_2 - kappa0_2 + tau dkappa_2/dt) = s M_c . e1`` and
        ``E Iz (kappa_1 - kappa0_1 + tau dkappa_1/dt) = -s M_c . e2`` (``s = +1`` at the
        element's first node, -1 at its second); the Kelvin-Voigt part is removed with the
        pointwise rate from ``V`` (a fraction ``tau omega`` of the signal, so its own h^2 error
        matters little; ignored when ``V`` is None).  ``eps0`` is taken pointwise.

        Parameters
        ----------
        X, V : ndarray, shape (..., ne, 4, 3)
            Leading dims (e.g. time) broadcast through every output.
        element, end : ndarray of int, shape (n,)
            The element and which of its nodes (0 first, 1 second) is supported.
        R : ndarray, shape (..., n, 3)
            Generalized force the support applies to the cable on that node's ``r_x``, N m.
        y, z : ndarray, shape (n,)
        """
        return self.end_strain_operator(element, end, y, z)(X, R, V)

    def end_strain_operator(self, element, end, y, z):
        """``(X, R, V) -> eps`` of ``end_strain_from_reaction`` at fixed supported ends, the
        reference data precomputed (the recorders call it for every block of steps)."""
        element = np.asarray(element, np.int64).reshape(-1)
        end = np.asarray(end, np.int64).reshape(-1)
        y = np.broadcast_to(np.asarray(y, float), end.shape)
        z = np.broadcast_to(np.asarray(z, float), end.shape)
        pd = self._point_data(element, end.astype(float))
        s = np.where(end == 0, 1.0, -1.0)
        framed = self.framed[element]
        damped = self.damping != 0.0

        def strain(X, R, V=None):
            R = np.asarray(R, float)
            Xe = X[..., element, :, :]                   # leading (time) dims broadcast
            a = np.einsum("ni,...nia->...na", pd["dN"], Xe)
            b = np.einsum("ni,...nia->...na", pd["ddN"], Xe)
            g = np.linalg.norm(a, axis=-1)
            t = a / g[..., None]
            e = list(section_directions(pd["t0"], t, pd["n1"], pd["n2"]))
            Mc = g[..., None] * np.cross(t, R)
            bend = [-s * _dot(Mc, e[1]) / self.C[0], s * _dot(Mc, e[0]) / self.C[1]]
            if V is not None and damped:
                Ve = V[..., element, :, :]
                ad = np.einsum("ni,...nia->...na", pd["dN"], Ve)
                bd = np.einsum("ni,...nia->...na", pd["ddN"], Ve)
                ud = np.stack([ad, bd], -2)
                # the element's own rates: framed d(kappa_i)/dt, frame-free e_i . dk/dt
                _, Jk, _ = _k_jacobian(a, b, pd["g0"])
                kdot = np.einsum("...pa,...pab->...b", ud, Jk)
                for i, n in enumerate((pd["n1"], pd["n2"])):
                    rate = _dot(kdot, e[i])
                    if np.any(framed):
                        _, G, _ = curvature_components(a, b, pd["g0"], pd["t0"], n, False)
                        rate = np.where(framed, np.einsum("...pa,...pa->...", G, ud), rate)
                    bend[i] = bend[i] - self.damping * rate
            out = np.zeros(g.shape + (3, 3))
            out[..., 0, 0] = g / pd["g0"] - 1.0 - bend[0] * y - bend[1] * z
            return out
        return strain

    def section_frames_at(self, X, element, xi):
        """(n, 3, 3), columns: unit tangent, section width (e1) and height (e2) directions
        (X (..., E, 4, 3) with leading state dimensions: frames (..., n, 3, 3)).

        ``e_i`` is the minimal rotation of the reference section direction at that material
        point from the reference tangent onto the current tangent (no twist coordinate);
        where the tangent has turned by exactly 180 degrees, the half turn about the
        reference width direction (``section_directions``).
        """
        element = np.asarray(element, np.int64).reshape(-1)
        xi = np.asarray(xi, float).reshape(-1)
        key = (element.tobytes(), xi.tobytes())  # recorders ask for the same stations
        if key not in self._frame_data:  # a few station sets are kept, not every one asked
            self._frame_data = {key: self._point_data(element, xi)} | dict(
                list(self._frame_data.items())[:15])
        pd = self._frame_data[key]
        a = np.einsum("ni,...nia->...na", pd["dN"], X[..., element, :, :])
        t = a / np.linalg.norm(a, axis=-1, keepdims=True)
        e1, e2 = section_directions(pd["t0"], t, pd["n1"], pd["n2"])
        return np.stack([t, e1, e2], axis=-1)

    def positions_at(self, X, element, xi, y=0.0, z=0.0):
        """World positions (..., n, 3) of points ``r + y e1 + z e2``; X (..., E, k, 3)."""
        element = np.asarray(element, np.int64).reshape(-1)
        xi = np.asarray(xi, float).reshape(-1)
        N, _, _ = hermite(xi, self.lengths[element])
        r = np.einsum("ni,...nia->...na", N, X[..., element, :, :])
        y = np.broadcast_to(np.asarray(y, float), xi.shape)
        z = np.broadcast_to(np.asarray(z, float), xi.shape)
        if not (np.any(y) or np.any(z)):
            return r
        F = self.section_frames_at(X, element, xi)
        return r + y[:, None] * F[..., 1] + z[:, None] * F[..., 2]
