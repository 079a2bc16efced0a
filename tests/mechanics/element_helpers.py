"""Test-only builders and solvers: meshes, a dense static Newton solver, an eigen solver and
an independent elastica reference (the product's solvers are the lead's)."""

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cable_sim.mechanics.elements.ancf3333 import ANCF3333
from cable_sim.mechanics.material import Material
from cable_sim.mechanics.section import Section

# The paper's cable (cable-sim tests/core/helpers.py): L, square 20 mm section, E, rho.
L, W, H, RHO, E = 0.3, 0.02, 0.02, 4200.0, 4.0e8


def material(nu=0.0, E_=E, rho=RHO):
    return Material(youngs_modulus=E_, shear_modulus=E_ / (2.0 * (1.0 + nu)), density=rho)


def square(h=H, w=W):
    return Section("rectangle", width=w, height=h)


def chain_connectivity(n_elements, first=0):
    """(start, middle, end) nodes of one chain's elements starting at node ``first``."""
    e = np.arange(n_elements)
    return first + np.stack([2 * e, 2 * e + 1, 2 * e + 2], axis=1)


def straight_nodes(length, n_elements, origin=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0),
                   width_dir=(0.0, 1.0, 0.0)):
    """Reference nodal vectors (2 ne + 1, 3, 3) of a straight chain."""
    t = np.asarray(axis, float) / np.linalg.norm(axis)
    n1 = np.asarray(width_dir, float) - np.dot(width_dir, t) * t
    n1 /= np.linalg.norm(n1)
    n2 = np.cross(t, n1)
    s = ANCF3333.node_fractions(n_elements) * length
    nn = len(s)
    p = np.asarray(origin, float) + s[:, None] * t
    return ANCF3333.reference_vectors(p, np.tile(t, (nn, 1)), np.tile(n1, (nn, 1)),
                                      np.tile(n2, (nn, 1)))


def arc_nodes(length, n_elements, curvature):
    """Nodes on a circular arc in the x-z plane (starting along +x, bending to +z)."""
    s = ANCF3333.node_fractions(n_elements) * length
    phi = curvature * s
    R = 1.0 / curvature
    p = np.stack([R * np.sin(phi), np.zeros_like(phi), R * (1 - np.cos(phi))], axis=1)
    t = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=1)
    n1 = np.tile([0.0, 1.0, 0.0], (len(s), 1))
    n2 = np.cross(t, n1)
    return ANCF3333.reference_vectors(p, t, n1, n2)


def beam(n_elements, length=L, section=None, mat=None, nodes=None, **kw):
    """One straight (or given) chain of ANCF3333 elements."""
    section = square() if section is None else section
    mat = material() if mat is None else mat
    nodes = straight_nodes(length, n_elements) if nodes is None else nodes
    return ANCF3333(nodes, chain_connectivity(n_elements), np.full(n_elements,
                    length / n_elements), section, mat, **kw)


def assemble(el, Ke):
    """Dense (n, n) matrix from element matrices (ne, 27, 27)."""
    Kg = np.zeros((el.n, el.n))
    d = el.element_dofs
    np.add.at(Kg, (d[:, :, None], d[:, None, :]), Ke)
    return Kg


def mass_matrix(el):
    """Dense consistent mass (n, n) = scatter of kron(mass, I3)."""
    Me = np.einsum("eij,ab->eiajb", el.mass, np.eye(3)).reshape(el.n_elements, 27, 27)
    return assemble(el, Me)


def load_vector(el, node, force):
    """Point force (3,) on a node's position r, shape (n,)."""
    f = np.zeros(el.n)
    f[9 * node: 9 * node + 3] = force
    return f


def gravity(el, g):
    """Generalised gravity force (n,) from the unit load."""
    return el.scatter(np.einsum("ei,a->eia", el.unit_load, np.asarray(g, float)))


def newton_static(el, loads, fixed, q0=None, steps=1, tol=1e-10, max_iter=40, start=None):
    """Static equilibrium f_int(q) = loads with the ``fixed`` dofs held at q0.

    Load stepping in ``steps`` equal increments from ``start`` (the load in equilibrium
    with q0; default zero) to ``loads``, full Newton at each; converged when the
    free-dof residual is below ``tol`` times the load norm or the Newton increment is at
    round-off (``1e-9`` of the displacement plus ``1e-15`` of q: with quadratic convergence
    the error is then far below either; small loads cannot push the residual below the
    round-off of ``C : A - S0``).  Returns q (n,).
    """
    q = el.ref_nodes.reshape(-1).copy() if q0 is None else np.array(q0, float)
    qs = q.copy()
    free = np.setdiff1d(np.arange(el.n), fixed)
    scale = max(np.linalg.norm(loads[free]), 1e-300)
    start = np.zeros_like(loads) if start is None else start
    for k in range(1, steps + 1):
        target = start + (loads - start) * (k / steps)
        for _ in range(max_iter):
            f, Ke, _ = el.global_jacobians(q)
            r = (target - f)[free]
            if np.linalg.norm(r) <= tol * scale:
                break
            Kf = assemble(el, Ke)[np.ix_(free, free)]
            dq = scipy.linalg.solve(Kf, r, assume_a="sym")
            q[free] += dq
            if np.linalg.norm(dq) <= (1e-9 * np.linalg.norm(q[free] - qs[free])
                                      + 1e-15 * np.linalg.norm(q[free])):
                break
        else:
            raise RuntimeError(f"Newton did not converge at load step {k}")
    return q


def linear_static(el, loads, fixed):
    """Small-deflection (linear theory) solution q_ref + K0^-1 loads, fixed dofs held."""
    q = el.ref_nodes.reshape(-1).copy()
    free = np.setdiff1d(np.arange(el.n), fixed)
    _, Ke, _ = el.global_jacobians(q)
    Kf = assemble(el, Ke)[np.ix_(free, free)]
    q[free] += scipy.linalg.solve(Kf, loads[free], assume_a="sym")
    return q


def tip_torque(el, node, T):
    """Generalised forces (n,) of an axial torque T (about the reference tangent e_x) on a
    node's section: (T/2) e_z on r_y and -(T/2) e_y on r_z, whose virtual work is
    T d(phi) for a rigid rotation d(phi) e_x of r_y = e_y, r_z = e_z."""
    f = np.zeros(el.n)
    f[9 * node + 3: 9 * node + 6] = [0.0, 0.0, 0.5 * T]
    f[9 * node + 6: 9 * node + 9] = [0.0, -0.5 * T, 0.0]
    return f


def frequencies(el, fixed, q=None, count=4):
    """Lowest natural frequencies (Hz) of the linearised system about q (default reference)."""
    q = el.ref_nodes.reshape(-1) if q is None else q
    free = np.setdiff1d(np.arange(el.n), fixed)
    _, Ke, _ = el.global_jacobians(q)
    K = assemble(el, Ke)[np.ix_(free, free)]
    M = mass_matrix(el)[np.ix_(free, free)]
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def elastica_tip(k):
    """Tip displacements (u/L shortening, w/L deflection) of an inextensible cantilever under
    a tip load perpendicular to its straight axis, ``k = P L^2 / (E I)`` (Mattiasson 1981),
    from the elastica ``theta'' = -k cos(theta)`` (s in [0, 1]) by shooting on theta'(0)."""

    def rhs(s, y):
        th, m, x, w = y
        return [m, -k * np.cos(th), np.cos(th), np.sin(th)]

    def end_moment(m0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, m0, 0.0, 0.0], rtol=1e-12, atol=1e-13)
        return sol.y[:, -1]

    m0 = brentq(lambda m: end_moment(m)[1], 1e-9, k, xtol=1e-14)
    th, m, x, w = end_moment(m0)
    return 1.0 - x, w


#: Mattiasson (1981) Table: k = P L^2 / EI -> (horizontal u/L, vertical w/L) tip values.
MATTIASSON = {1.0: (0.05643, 0.30172), 2.0: (0.16064, 0.49346), 5.0: (0.38763, 0.71379),
              10.0: (0.55500, 0.81061)}


def order(errors):
    """Observed orders log2(e_h / e_{h/2}) of successive halvings."""
    e = np.abs(np.asarray(errors, float))
    return np.log2(e[:-1] / e[1:])

