"""The cable: chains of beam elements of one kind, their reference shapes and global assembly.

A cable is one or more *chains* (the scene's ``[cable]`` and ``[[cables]]``), meshed with
one element kind (``cable_sim.mechanics.elements``).  Node ``k`` owns the coordinates
``q[c k : c (k + 1)]`` with ``c = element.coords_per_node``: its nodal vectors in the
element's order (``element.vectors``), world frame.  Nodes of a chain are contiguous and no
element spans two chains.  Node offsets are asked of the cable (``node_offset``), never
computed from a literal size.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from cable_sim.mechanics.elements.registry import element_class


@dataclass(frozen=True)
class ChainShape:
    """A chain's stress-free reference centre line: straight, or a circular arc.

    Straight: from ``origin`` along ``axis``.  Arc (``curvature != 0``): starts at
    ``origin`` along ``axis`` and bends towards the section's height direction
    ``axis x width`` with radius ``1 / curvature``.  ``width_direction`` (made orthogonal
    to ``axis``) is the section's y direction at the start.  World frame, m.
    """

    length: float
    elements: int
    origin: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (1.0, 0.0, 0.0)
    width_direction: tuple = (0.0, 1.0, 0.0)
    curvature: float = 0.0

    def start_frame(self):
        """Unit tangent, width and height directions at the start, world."""
        t = np.asarray(self.axis, float)
        t = t / np.linalg.norm(t)
        w = np.asarray(self.width_direction, float)
        w = w - np.dot(w, t) * t
        if np.linalg.norm(w) < 1e-12:
            raise ValueError("cable width direction is parallel to the cable axis")
        w = w / np.linalg.norm(w)
        return t, w, np.cross(t, w)

    def frames(self, s):
        """Points and unit frames at arc lengths ``s`` (k,): ``p, t, n1, n2`` each (k, 3)."""
        s = np.asarray(s, float)[:, None]
        t0, w0, h0 = self.start_frame()
        o = np.asarray(self.origin, float)
        k = self.curvature
        if k == 0.0:
            one = np.ones_like(s)
            return o + s * t0, one * t0, one * w0, one * h0
        phi = k * s
        c, sn = np.cos(phi), np.sin(phi)
        p = o + (sn * t0 + (1.0 - c) * h0) / k
        return p, c * t0 + sn * h0, np.ones_like(s) * w0, -sn * t0 + c * h0


class Cable:
    """Global vectors and matrices of a cable from its element kernels.

    Parameters
    ----------
    chains : list of ChainShape
    element : str
        Element kind (``cable_sim.mechanics.elements.registry``).
    section, material
        ``cable_sim.mechanics.material`` objects shared by every chain.
    **options
        Passed to the element: ``damping``, ``kernels``, ``integration``.
    """

    def __init__(self, chains, element, section, material, **options):
        cls = element_class(element)
        nodes, conn, lengths, self.chains, widths = [], [], [], [], []
        first = 0
        for shape in chains:
            frac = cls.node_fractions(shape.elements)
            p, t, n1, n2 = shape.frames(frac * shape.length)
            nodes.append(cls.reference_vectors(p, t, n1, n2))
            widths.append(n1)
            step = cls.nodes_per_element - 1
            starts = first + step * np.arange(shape.elements)
            conn.append(starts[:, None] + np.arange(cls.nodes_per_element)[None, :])
            lengths.append(np.full(shape.elements, shape.length / shape.elements))
            self.chains.append((first, len(frac)))
            first += len(frac)
        self.shapes = list(chains)
        ref = np.concatenate(nodes)
        self.connectivity = np.concatenate(conn)
        if "r_y" not in cls.vectors:
            # no section vectors: the element is told where the section's width points
            options["width_directions"] = np.concatenate(widths)
        self.element = cls(ref, self.connectivity, np.concatenate(lengths), section, material,
                           **options)
        el = self.element
        self.n_nodes, self.n_elements, self.n = el.n_nodes, el.n_elements, el.n
        self.coords_per_node = el.coords_per_node
        self.q_ref = ref.reshape(-1).copy()
        #: chain index of every element and its start's arc length within the chain, m
        self.element_chain = np.concatenate([np.full(s.elements, i)
                                             for i, s in enumerate(chains)])
        self.element_start = np.concatenate([np.arange(s.elements) * s.length / s.elements
                                             for s in chains])
        dofs = el.element_dofs
        kk = dofs.shape[1]
        self._coo_rows = np.repeat(dofs, kk, axis=1).ravel()
        self._coo_cols = np.tile(dofs, (1, kk)).ravel()
        self._mass_e = np.einsum("eij,ab->eiajb", el.mass, np.eye(3)).reshape(-1, kk, kk)
        #: half bandwidth of the mass and stiffness blocks in node order
        self.band = self.coords_per_node * el.nodes_per_element - 1

    # --- layout -------------------------------------------------------------------------
    def node_offset(self, chain, end):
        """Coordinate offset of a chain's ``"start"`` or ``"end"`` node."""
        f, n = self.chains[chain]
        return self.coords_per_node * (f + (n - 1 if end == "end" else 0))

    def vector_offset(self, node_offset, vector):
        """Coordinate offset of a nodal vector (``"r"``, ``"r_x"``, ...) of a node."""
        return node_offset + 3 * self.element.vectors.index(vector)

    def has_vector(self, vector):
        """True when the element's nodes carry ``vector``."""
        return vector in self.element.vectors

    @property
    def tip_offset(self):
        """Coordinate offset of the free end: the last node of the last chain."""
        return self.node_offset(len(self.chains) - 1, "end")

    # --- matrices -----------------------------------------------------------------------
    def mass_sparse(self):
        """The consistent mass matrix, CSC (n, n)."""
        return sp.csc_matrix((self._mass_e.ravel(), (self._coo_rows, self._coo_cols)),
                             shape=(self.n, self.n))

    def mass_dense(self):
        """The consistent mass matrix, dense (n, n) (small meshes only)."""
        return self.scatter_dense(self._mass_e)

    @property
    def total_mass(self):
        """Mass from the consistent mass matrix's rigid translation mode, kg."""
        u = np.zeros(self.n)
        u[0::self.coords_per_node] = 1.0
        return float(u @ (self.mass_sparse() @ u))

    def gravity(self, g):
        """Generalized gravity force, shape (n,); ``g`` in the world frame, m/s^2."""
        fe = np.einsum("ei,a->eia", self.element.unit_load, np.asarray(g, float))
        return self.element.scatter(fe)

    def scatter_dense(self, Ke, out=None):
        """Add element matrices (ne, 3k, 3k) into a dense (n, n) matrix, returned.

        One fancy-indexed add per pair of local nodes (a, b): for a fixed pair the global
        nodes of different elements are distinct, so ``+=`` is exact with no element loop.
        """
        c, nn = self.coords_per_node, self.n_nodes
        if out is None:
            out = np.zeros((self.n, self.n))
        V = out.reshape(nn, c, nn, c)
        npe = self.element.nodes_per_element
        Kb = Ke.reshape(-1, npe, c, npe, c)
        conn = self.connectivity
        for a in range(npe):
            for b in range(npe):
                V[conn[:, a], :, conn[:, b], :] += Kb[:, a, :, b, :]
        return out

    def scatter_coo(self, Ke, offset=0):
        """Element matrices as COO triplets (rows, cols, values) at a global offset."""
        return self._coo_rows + offset, self._coo_cols + offset, Ke.ravel()

    # --- forces -------------------------------------------------------------------------
    def internal_force(self, q, v=None):
        """Elastic plus damping force, shape (n,)."""
        return self.element.global_forces(q, v)

    def internal_force_jacobians(self, q, v=None):
        """Internal force (n,) and element Jacobians (ne, 3k, 3k) w.r.t. q and v."""
        return self.element.global_jacobians(q, v)

    def strain_energy(self, q):
        """Total elastic strain energy, J."""
        return float(self.element.strain_energy(self.element.element_vectors(q)).sum())

    # --- geometry -----------------------------------------------------------------------
    def element_vectors(self, q):
        """Element nodal vectors (..., ne, k, 3) of coordinates q (..., n) or more (a block
        of states at once: one gather, what ``element.element_vectors`` gives state by
        state)."""
        el = self.element
        k = el.element_dofs.shape[1] // 3
        q = np.asarray(q, float)[..., : self.n]
        return q[..., el.element_dofs].reshape(q.shape[:-1] + (el.n_elements, k, 3))

    def node_positions(self, q):
        """Node positions (..., n_nodes, 3) of coordinates q (..., n), world frame, m (a
        view of ``q``)."""
        q = np.asarray(q, float)[..., : self.n]
        return q.reshape(q.shape[:-1] + (self.n_nodes, -1, 3))[..., 0, :]

    def locate(self, chain, s):
        """Element index and axial position xi of arc length ``s`` (m) on a chain."""
        shape = self.shapes[chain]
        if not -1e-12 <= s <= shape.length + 1e-12:
            raise ValueError(f"arc length {s:g} m is not on cable {chain} (0 to "
                             f"{shape.length:g} m)")
        h = shape.length / shape.elements
        e = min(int(s / h), shape.elements - 1)
        first = sum(sh.elements for sh in self.shapes[:chain])
        return first + e, min(max(s / h - e, 0.0), 1.0)

    def centerline(self, q, per_element=8):
        """Points along every chain's axis, shape (n_elements * per_element + chains, 3).

        Chains follow each other; each ends with its last node's position."""
        e_list, xi_list = [], []
        start = 0
        for shape in self.shapes:
            ne = shape.elements
            e = np.repeat(np.arange(start, start + ne), per_element)
            xi = np.tile(np.arange(per_element) / per_element, ne)
            e_list += [e, [start + ne - 1]]
            xi_list += [xi, [1.0]]
            start += ne
        X = self.element.element_vectors(q[: self.n])
        return self.element.positions_at(X, np.concatenate(e_list), np.concatenate(xi_list))
