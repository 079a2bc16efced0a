"""The interface every beam element kind offers (``typing.Protocol``), and its kernel bundle.

An element class holds a *mesh* of elements of one kind (every chain of a cable).  The
cable, the constraints, the model and the compiled stepper use only what is declared here,
so a new kind is one module beside ``ancf3243.py`` (and its kernels) plus a line in
``registry.py``.  Shapes: ``nv = len(vectors)`` nodal vectors of 3 world components a node,
``k = nv * nodes_per_element`` nodal vectors an element, ``n = 3 * nv * n_nodes``
coordinates of the mesh.
"""

import importlib
from dataclasses import dataclass
from typing import Callable, ClassVar, Protocol

import numpy as np

#: Constraint kinds a node may support: its position ``r``; the direction of its tangent
#: (``r_x`` is a nodal vector); the orientation of its section (``r_y``, ``r_z`` are); all
#: of its nodal vectors (a full clamp).
CONSTRAINT_KINDS = ("position", "tangent", "section", "full")


def compiled_kernels(module, kernels):
    """An element kind's numba kernels, ``cable_sim.mechanics.elements.<module>``, when
    ``kernels`` is "numba" and numba imports; else None (the numpy path, the tested
    reference, is used).  Imported by the first element built with them rather than with
    the element's module: numba's import and start-up cost about a second, more than a short
    run's steps (``solver.kernels = "auto"``)."""
    if kernels != "numba":
        return None
    try:
        return importlib.import_module(f"{__package__}.{module}")
    except ImportError:  # numba missing
        return None


@dataclass(frozen=True)
class ForceKernel:
    """An element's compiled internal-force kernel, as the fused stepper calls it.

    ``kind`` selects the element's kernel in ``_kernels.element_force`` (a numba function
    cannot be cached with another numba function as an argument, so kernels are chosen by
    number); ``floats`` and ``ints`` are the flat arrays the kernel unpacks (its
    precomputed tensors and connectivity).  ``force(q, v, tau)`` equals ``global_forces``
    (tested).
    """

    kind: int
    floats: np.ndarray
    ints: np.ndarray

    def force(self, q, v, tau):
        """Internal force of the mesh, (n,), through the compiled kernel."""
        from cable_sim.mechanics.elements._kernels import element_force
        return element_force(self.kind, q, v, tau, self.floats, self.ints)


class Element(Protocol):
    """A mesh of beam elements of one kind (see the module docstring for shapes)."""

    kind: ClassVar[str]
    vectors: ClassVar[tuple]            # nodal vector names, e.g. ("r", "r_x", "r_y", "r_z")
    nodes_per_element: ClassVar[int]
    torsion: ClassVar[bool]             # carries the section's orientation (and twist)
    constraint_kinds: ClassVar[frozenset]

    n_nodes: int
    n_elements: int
    coords_per_node: int
    n: int
    element_dofs: np.ndarray            # (ne, 3k) global coordinate indices
    mass: np.ndarray                    # (ne, k, k) scalar consistent mass
    unit_load: np.ndarray               # (ne, k): integral of rho N dV
    damping: float                      # Kelvin-Voigt retardation time, s
    kernel: object                      # ForceKernel or None

    @staticmethod
    def node_fractions(n_elements: int) -> np.ndarray:
        """Arc-length fractions in [0, 1] of a chain's nodes."""

    @staticmethod
    def reference_vectors(p, t, n1, n2) -> np.ndarray:
        """Nodal vectors (n_nodes, nv, 3) of a stress-free reference from centre-line
        points and the unit tangent, width and height directions there."""

    def element_vectors(self, q) -> np.ndarray:
        """(ne, k, 3) from the mesh's coordinates (n,)."""

    def forces(self, X, V=None) -> np.ndarray:
        """Internal force (elastic + damping) per element, (ne, k, 3); numpy reference."""

    def jacobians(self, X, V=None):
        """``f`` (ne, k, 3), ``K = df/dq_e`` (ne, 3k, 3k), ``Cd = df/dv_e`` or None."""

    def scatter(self, fe) -> np.ndarray:
        """Element vectors (ne, k, 3) summed into the global (n,)."""

    def global_forces(self, q, v=None) -> np.ndarray:
        """Internal force of the mesh, (n,)."""

    def global_jacobians(self, q, v=None):
        """``f`` (n,), ``K`` (ne, 3k, 3k), ``Cd`` or None."""

    def strain_energy(self, X) -> np.ndarray:
        """Elastic strain energy per element, J, (ne,)."""

    def strain_operator(self, element, xi, y, z) -> Callable:
        """``X -> eps`` (n, 3, 3): Green-Lagrange strain at material points in their local
        frame (axis 0 along the cable, 1 width, 2 height)."""

    def positions_at(self, X, element, xi, y=0.0, z=0.0) -> np.ndarray:
        """World positions (..., n, 3) of material points; ``X`` (..., E, k, 3) may carry
        leading (state) dimensions."""

    def section_frames_at(self, X, element, xi) -> np.ndarray:
        """(n, 3, 3): columns the unit tangent, width and height directions, world."""
