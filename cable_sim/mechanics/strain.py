"""Strain, stress and the counted fatigue quantity at points of interest (paper Sec. 2.3).

A point of interest is (element, axial position xi in [0, 1], section offsets y, z).  The
Green-Lagrange strain tensor (Eq. 6) is evaluated in the point's local material frame
(``eps_11`` axial); the stress is the St. Venant-Kirchhoff second Piola-Kirchhoff stress
``S = lambda tr(eps) I + 2 mu eps`` (Eqs. 7-8; in Voigt form with engineering shear strains
``gamma_ij = 2 eps_ij``, ``sigma = E_voigt [eps_11, eps_22, eps_33, gamma_23, gamma_13,
gamma_12]``), and its principal values are the eigenvalues of S.

Default points, as in the paper: the top (z = +h/2) and bottom (z = -h/2) surfaces of every
element on the section's centre line (y = 0), at the element's end next to the base for
the first element (xi = 0, the clamp, where the bending moment of a clamped cable peaks)
and at mid-element (xi = 0.5) for the others.  Scenes add their own points.
"""

from dataclasses import dataclass

import numpy as np

#: Counted quantities: name -> description (the default first).
QUANTITIES = {
    "abs_max_principal": "signed principal stress of largest magnitude, Pa",
    "max_principal": "maximum principal stress, Pa",
    "signed_von_mises": "von Mises stress with the sign of the abs-max principal, Pa",
    "axial_stress": "axial normal stress S_11, Pa",
    "axial_strain": "axial Green-Lagrange strain eps_11 (strain-life curves), 1",
}


@dataclass(frozen=True)
class Point:
    """A named point of interest; element is 0-based here (names use 1-based numbers)."""

    name: str
    element: int
    xi: float
    y: float
    z: float


def default_points(n_elements, height):
    """Top and bottom of every element (see the module docstring for the positions)."""
    pts = []
    for e in range(n_elements):
        xi = 0.0 if e == 0 else 0.5
        pts.append(Point(f"elem{e + 1}_top", e, xi, 0.0, 0.5 * height))
        pts.append(Point(f"elem{e + 1}_bottom", e, xi, 0.0, -0.5 * height))
    return pts


def stress_from_strain(eps, material):
    """Second Piola-Kirchhoff stress (..., 3, 3) of an isotropic St. Venant-Kirchhoff solid."""
    lam, mu = material.lame()
    tr = np.trace(eps, axis1=-2, axis2=-1)
    return lam * tr[..., None, None] * np.eye(3) + 2 * mu * eps


def counted_quantities(eps, S):
    """All counted quantities from strain and stress tensors (..., 3, 3): name -> (...)."""
    p = np.linalg.eigvalsh(S)                       # ascending principal stresses
    absmax = np.where(np.abs(p[..., 0]) > np.abs(p[..., 2]), p[..., 0], p[..., 2])
    dev = S - np.trace(S, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)
    vm = np.sqrt(1.5 * np.einsum("...ij,...ij->...", dev, dev))
    return {"abs_max_principal": absmax, "max_principal": p[..., 2],
            "signed_von_mises": np.where(absmax < 0, -vm, vm),
            "axial_stress": S[..., 0, 0], "axial_strain": eps[..., 0, 0]}


class PointEvaluator:
    """Strain, stress and every counted quantity at fixed points of interest of a cable.

    The element's strain operator precomputes what does not change in time, so one
    evaluation is a few batched products (the recorders call it every output step).
    """

    def __init__(self, cable, points):
        self.cable, self.points = cable, list(points)
        el = cable.element
        for p in self.points:
            if not 0 <= p.element < cable.n_elements:
                raise ValueError(f"point {p.name}: element {p.element + 1} is not in "
                                 f"1..{cable.n_elements}")
            if not (0.0 <= p.xi <= 1.0 and el.section.contains(p.y, p.z)):
                raise ValueError(f"point {p.name}: xi must be in [0, 1] and (y, z) inside "
                                 "the section")
        self._strain = el.strain_operator(np.array([p.element for p in self.points], int),
                                          np.array([p.xi for p in self.points], float),
                                          np.array([p.y for p in self.points], float),
                                          np.array([p.z for p in self.points], float))

    def evaluate(self, q):
        """Strain tensors (P, 3, 3), stresses (P, 3, 3) and quantities at coordinates q."""
        el = self.cable.element
        eps = self._strain(el.element_vectors(q[: self.cable.n]))
        S = stress_from_strain(eps, el.material)
        return eps, S, counted_quantities(eps, S)
