"""Strain, stress and the counted fatigue quantity at points of interest (paper Sec. 2.3).

A point of interest is (element, axial position xi in [0, 1], section offsets y, z).  The
Green-Lagrange strain tensor (Eq. 6) is evaluated in the point's local material frame
(``eps_11`` axial); the stress is the St. Venant-Kirchhoff second Piola-Kirchhoff stress
``S = lambda tr(eps) I + 2 mu eps`` (Eqs. 7-8; in Voigt form with engineering shear strains
``gamma_ij = 2 eps_ij``, ``sigma = E_voigt [eps_11, eps_22, eps_33, gamma_23, gamma_13,
gamma_12]``), and its principal values are the eigenvalues of S.

Default points (``default_points``): every element's ends and middle on every chain, at the
top, bottom and both sides of the section, so the critical fibre is among them wherever
the cable bends most (the clamp, the bracket end, a side fibre of a cable bending sideways).
Scenes add their own points by arc length.
"""

from dataclasses import dataclass

import numpy as np

#: Counted quantities: name -> description (the default first).
QUANTITIES = {
    "abs_max_principal": "signed principal stress of largest magnitude, Pa",
    "max_principal": "maximum principal stress, Pa",
    "signed_von_mises": "von Mises stress with the sign of the abs-max principal, Pa",
    "axial_stress": "axial normal stress S_11, Pa",
    "axial_strain": "axial strain eps_11 (strain-life curves; Green-Lagrange for ancf3243 and "
                    "ancf3333, the fibre's engineering strain for ancf_cable), 1",
}


@dataclass(frozen=True)
class Point:
    """A named point of interest; element is 0-based here (names use 1-based numbers)."""

    name: str
    element: int
    xi: float
    y: float
    z: float


#: The fibres of the default points: name -> angle around the section from its top (+z)
#: towards +y, rad.
SIDES = {"top": 0.0, "left": 0.5 * np.pi, "bottom": np.pi, "right": -0.5 * np.pi}


def station_name(chain, s):
    """``s150mm`` (``cable1_s150mm`` on a further chain): a station's name by arc length."""
    mm = round(s * 1000.0, 1)
    text = f"s{mm:g}mm"
    return text if chain == 0 else f"cable{chain}_{text}"


def default_points(chains, section):
    """Every element's ends and middle on every chain, at the top, bottom and both sides.

    ``chains`` is a list of ``(length, elements)``; a point at a node between two elements
    belongs to the element that starts there (the last node to the last element).  Names:
    ``station_name`` + ``_top`` / ``_bottom`` / ``_left`` (+y) / ``_right`` (-y).
    """
    pts, first = [], 0
    for c, (length, ne) in enumerate(chains):
        for k in range(2 * ne + 1):
            e, xi = (k // 2, 0.5 * (k % 2)) if k < 2 * ne else (ne - 1, 1.0)
            s = length * k / (2 * ne)
            for side, angle in SIDES.items():
                y, z = section.surface_point(angle)
                pts.append(Point(f"{station_name(c, s)}_{side}", first + e, xi, y, z))
        first += ne
    return pts


def locate(chains, chain, s):
    """Global element index and axial position xi of arc length ``s`` on a chain of a cable
    meshed uniformly (``chains``: list of ``(length, elements)``)."""
    length, ne = chains[chain]
    first = sum(n for _, n in chains[:chain])
    h = length / ne
    e = min(int(s / h), ne - 1)
    return first + e, min(max(s / h - e, 0.0), 1.0)


def stress_from_strain(eps, material):
    """Second Piola-Kirchhoff stress (..., 3, 3) of an isotropic St. Venant-Kirchhoff solid."""
    lam, mu = material.lame()
    tr = np.trace(eps, axis1=-2, axis2=-1)
    return lam * tr[..., None, None] * np.eye(3) + 2 * mu * eps


#: Elements whose points are in a beam's stress state (``beam_stress``).
BEAM_STRESS = {"ancf3333"}


def beam_stress(eps, material):
    """A beam fibre's stress (..., 3, 3) from its strain tensor: ``S_11 = E eps_11`` and the
    transverse shears ``S_1j = 2 G eps_1j``, the section free of normal and in-plane stress.

    For ``ancf3333``, whose section fields are linear: a bent fibre's section cannot contract
    by ``-nu kappa z`` there, so Lame's ``S_11 = (lambda + 2 mu) eps_11 + lambda (eps_22 +
    eps_33)`` would be Poisson-locked (``(1 - nu) / ((1 + nu)(1 - 2 nu))`` times the fibre's
    ``E kappa z``: 1.41 at nu = 0.316, measured on the KR16 bracket against its torque) and
    would carry the section's own stretch (``lambda (eps_22 + eps_33)``, 6e4 Pa there, mesh
    dependent), where the element's energy (NGG's enhanced continuum ``D0 + Dv``) gives the
    bending moment ``E I kappa`` and a uniaxial fibre.
    """
    S = np.zeros_like(eps)
    S[..., 0, 0] = material.youngs_modulus * eps[..., 0, 0]
    S[..., 0, 1:] = 2.0 * material.shear_modulus * eps[..., 0, 1:]
    S[..., 1:, 0] = S[..., 0, 1:]
    return S


def counted_quantities(eps, S, uniaxial=False):
    """All counted quantities from strain and stress tensors (..., 3, 3): name -> (...).

    ``uniaxial``: the stress is ``S_11`` alone (a beam-theory element's fibre), whose
    principal values are ``S_11`` and two zeros (no eigen-solve needed).
    """
    if uniaxial:
        s11 = S[..., 0, 0]
        zero = np.zeros_like(s11)
        p = np.stack([np.minimum(s11, zero), zero, np.maximum(s11, zero)], axis=-1)
    else:
        p = np.linalg.eigvalsh(S)                   # ascending principal stresses
    absmax = np.where(np.abs(p[..., 0]) > np.abs(p[..., 2]), p[..., 0], p[..., 2])
    dev = S - np.trace(S, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)
    vm = np.sqrt(1.5 * np.einsum("...ij,...ij->...", dev, dev))
    return {"abs_max_principal": absmax, "max_principal": p[..., 2],
            "signed_von_mises": np.where(absmax < 0, -vm, vm),
            "axial_stress": S[..., 0, 0], "axial_strain": eps[..., 0, 0]}


#: Element kind -> (the node's vectors whose support reaction gives a held end's strain,
#: those a constraint must hold to be a support): the tangent of the cable element; the
#: position and section of ancf3333 (its force and torque; a pinned end is no support).
SUPPORT_VECTORS = {"ancf_cable": (("r_x",), ("r_x",)),
                   "ancf3333": (("r", "r_y", "r_z"), ("r_y", "r_z"))}


class PointEvaluator:
    """Strain, stress and every counted quantity at fixed points of interest of a cable.

    The element's strain operator precomputes what does not change in time, so one
    evaluation is a few batched products (the recorders call it every output step).

    ``recovery`` (for elements whose strain converges slowly pointwise: ``ancf3243``, whose
    section gradients are linear along the element, so its bending strain is the element's
    mean curvature and converges as O(h) at a clamp): the strain at a point is interpolated
    linearly in arc length between the mid-points of the two nearest elements of its chain
    (extrapolated beyond the first and last mid-point), where the element's curvature is
    superconvergent; a chain of one element keeps the pointwise strain.
    """

    def __init__(self, cable, points, recovery=False, model=None):
        self.cable, self.points = cable, list(points)
        el = cable.element
        for p in self.points:
            if not 0 <= p.element < cable.n_elements:
                raise ValueError(f"point {p.name}: element {p.element + 1} is not in "
                                 f"1..{cable.n_elements}")
            if not (0.0 <= p.xi <= 1.0 and el.section.contains(p.y, p.z)):
                raise ValueError(f"point {p.name}: xi must be in [0, 1] and (y, z) inside "
                                 "the section")
        samples = self._samples(recovery == "midpoint" or recovery is True)
        #: True when the points' strain is a beam element's fibre strain eps_11 alone (the
        #: tensor then is diag(eps_11, -nu eps_11, -nu eps_11))
        self.fibre = not el.torsion and hasattr(el, "fibre_strain_operator")
        make = el.fibre_strain_operator if self.fibre else el.strain_operator
        self._strain = make(samples[0], samples[1], samples[2], samples[3])
        W = samples[4]                         # (P, S): point strain = W @ sample strain
        # pointwise (W = I) needs no product; else a BLAS product, not a P x S einsum
        self._weights = None if W.shape[0] == W.shape[1] and np.array_equal(W, np.eye(len(W))) else W
        self._supports = (self._find_supports(model)
                          if recovery == "reaction" and model is not None else [])
        if self._supports:
            idx = [i for i, _, _ in self._supports]
            self._support_index = np.array(idx, int)
            self._end_strain = el.end_strain_operator(
                [self.points[i].element for i in idx], [e for _, e, _ in self._supports],
                [self.points[i].y for i in idx], [self.points[i].z for i in idx])

    def _find_supports(self, model):
        """Points at a chain end whose direction a constraint holds: (point index, end,
        indices (k, 3 v) in ``Model.constraint_forces`` of the node's ``SUPPORT_VECTORS`` for
        each of the k constraints acting on it; ``model.n_forces``, a zero, where one does
        not act on a vector).  Their strain comes from the support's reaction
        (``element.end_strain_operator``)."""
        cab, el = self.cable, self.cable.element
        vectors, held = SUPPORT_VECTORS.get(el.kind, ((), ()))
        if not vectors:
            return []
        self._model = model
        model.force_slices   # sets model.n_forces
        out = []
        for i, p in enumerate(self.points):
            chain = int(cab.element_chain[p.element])
            first, count = cab.chains[chain]
            node = int(cab.connectivity[p.element, 0 if p.xi == 0.0 else -1])
            at_end = (p.xi == 0.0 and node == first) or (p.xi == 1.0 and node == first + count - 1)
            if not at_end:
                continue
            base = cab.coords_per_node * node
            cols = [cab.vector_offset(base, v) + k for v in vectors for k in range(3)]
            need = [cab.vector_offset(base, v) + k for v in held for k in range(3)]
            acting = []
            for c in model.constraints:
                # a support of this node (a clamp, bracket or clip there: not a clip elsewhere
                # on the element, nor a junction), holding the direction
                if getattr(c, "role", None) is None or c.role.node != base:
                    continue
                pos = {int(col): j for j, col in enumerate(c.cols)}
                if all(int(k) in pos for k in need):
                    start = model.force_slices[id(c)][1].start
                    acting.append([start + pos[int(k)] if int(k) in pos else model.n_forces
                                   for k in cols])
            if acting:
                out.append((i, 0 if p.xi == 0.0 else 1, np.array(acting, np.int64)))
        return out

    def _samples(self, recovery):
        """Sample points (element, xi, y, z) and the weights (P, S) that combine them."""
        P = len(self.points)
        if not recovery:
            return ([p.element for p in self.points], [p.xi for p in self.points],
                    [p.y for p in self.points], [p.z for p in self.points], np.eye(P))
        cab = self.cable
        rows, e_s, xi_s, y_s, z_s = [], [], [], [], []
        for p in self.points:
            chain = cab.element_chain[p.element]
            elems = np.where(cab.element_chain == chain)[0]
            if len(elems) < 2:
                pairs = [(p.element, p.xi, 1.0)]
            else:
                h = cab.shapes[chain].length / cab.shapes[chain].elements
                s = cab.element_start[p.element] + p.xi * h
                mids = cab.element_start[elems] + 0.5 * h
                k = int(np.clip(np.searchsorted(mids, s) - 1, 0, len(elems) - 2))
                w = (s - mids[k]) / (mids[k + 1] - mids[k])
                pairs = [(elems[k], 0.5, 1.0 - w), (elems[k + 1], 0.5, w)]
            row = {}
            for e, xi, w in pairs:
                j = len(e_s)
                e_s.append(e), xi_s.append(xi), y_s.append(p.y), z_s.append(p.z)
                row[j] = w
            rows.append(row)
        W = np.zeros((P, len(e_s)))
        for i, row in enumerate(rows):
            for j, w in row.items():
                W[i, j] = w
        return e_s, xi_s, y_s, z_s, W

    def element_vectors(self, q):
        """Element nodal vectors (..., ne, k, 3) of coordinates q (..., n)."""
        return self.cable.element_vectors(q)

    def evaluate(self, q, lam=None, v=None, t=0.0, fc=None, tensors=True):
        """Strain tensors (..., P, 3, 3), stresses and quantities at coordinates q (n,) or a
        block of them (T, n) (with ``lam`` (T, m), ``v`` (T, n), ``t`` (T,)); with the
        multipliers, supported ends' strain comes from the reaction when the evaluator was
        made with ``recovery = "reaction"``.  ``fc`` (..., model.n_forces), the constraints'
        forces where the stepper gave them, saves computing them from ``lam``.  Without
        ``tensors`` the first two are None (a beam element's quantities need none)."""
        el = self.cable.element
        X = self.element_vectors(q)
        eps = self._strain(X)
        if self._weights is not None:
            if self.fibre:
                eps = eps @ self._weights.T
            else:
                flat = eps.reshape(eps.shape[:-2] + (9,))
                eps = (self._weights @ flat).reshape(flat.shape[:-2] + (-1, 3, 3))
        if self._supports and (lam is not None or fc is not None):
            V = None if v is None else self.element_vectors(v)
            if fc is None:
                fc = self._constraint_forces(np.asarray(q), np.asarray(lam), t)
            fc = np.asarray(fc)   # a zero after the forces: where a support skips a vector
            fc = np.concatenate([fc, np.zeros(fc.shape[:-1] + (1,))], axis=-1)
            R = np.stack([fc[..., idx].sum(axis=-2) for _, _, idx in self._supports], axis=-2)
            end = self._end_strain(X, R, V)
            if self.fibre:
                eps[..., self._support_index] = end[..., 0, 0]
            else:
                eps[..., self._support_index, :, :] = end
        if self.fibre:
            # the fibre is in uniaxial stress: S_11 = E eps_11, its principal stresses S_11
            # and two zeros, its von Mises stress |S_11|
            s11 = el.material.youngs_modulus * eps
            qty = {"abs_max_principal": s11, "max_principal": np.maximum(s11, 0.0),
                   "signed_von_mises": s11, "axial_stress": s11, "axial_strain": eps}
            if not tensors:
                return None, None, qty
            e = eps
            eps = np.zeros(e.shape + (3, 3))
            eps[..., 0, 0] = e
        if not el.torsion:
            # a beam-theory element gives the fibre strain only; the fibre is in uniaxial
            # stress, so it contracts by -nu eps and carries S_11 = E eps_11 alone
            eps = eps.copy()
            eps[..., 1, 1] = eps[..., 2, 2] = -el.material.poisson * eps[..., 0, 0]
        S = (beam_stress if el.kind in BEAM_STRESS else stress_from_strain)(eps, el.material)
        if not self.fibre:
            qty = counted_quantities(eps, S, uniaxial=not el.torsion)
        return eps, S, qty

    def _constraint_forces(self, q, lam, t):
        """``Model.constraint_forces`` of one state (n,) or a block of them (T, n)."""
        md = self._model
        if q.ndim == 1:
            return md.constraint_forces(q, t, lam)
        T = np.broadcast_to(np.asarray(t, float), (len(q),))
        return np.array([md.constraint_forces(q[k], T[k], lam[k]) for k in range(len(q))])
