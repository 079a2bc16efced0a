"""Small test-only tools: meshes, a static Newton solver with load stepping, an eigen solve.

The product's solvers are the lead's; these exist so the element tests stand alone.
"""

import numpy as np
import scipy.linalg


from cable_sim.mechanics.elements.ancf_cable import ANCFCable
from cable_sim.mechanics.material import Material
from cable_sim.mechanics.section import Section

#: The paper's cable (cable-sim Table 2): 0.3 m, 0.02 x 0.02 m, E = 4e8 Pa, rho = 4200.
L, W, H, RHO, E, G = 0.3, 0.02, 0.02, 4200.0, 4.0e8, 2.0e8
MAT = Material(E, G, RHO)
SQUARE = Section("rectangle", width=W, height=H)


def straight(n, length=L, origin=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0)):
    """Reference nodes (n + 1, 2, 3), connectivity (n, 2), lengths (n,) of a straight chain."""
    t = np.asarray(axis, float) / np.linalg.norm(axis)
    s = np.linspace(0.0, length, n + 1)
    ref = np.stack([np.asarray(origin, float) + s[:, None] * t, np.tile(t, (n + 1, 1))], 1)
    conn = np.stack([np.arange(n), np.arange(1, n + 1)], 1)
    return ref, conn, np.full(n, length / n)


def arc(n, length, curvature, origin=(0.0, 0.0, 0.0)):
    """A circular arc in the x-z plane from ``origin`` along +x bending to +z."""
    s = np.linspace(0.0, length, n + 1)
    phi, R = curvature * s, 1.0 / curvature
    p = np.stack([R * np.sin(phi), 0 * s, R * (1 - np.cos(phi))], 1) + np.asarray(origin, float)
    t = np.stack([np.cos(phi), 0 * s, np.sin(phi)], 1)
    conn = np.stack([np.arange(n), np.arange(1, n + 1)], 1)
    return np.stack([p, t], 1), conn, np.full(n, length / n)


def chains(*meshes):
    """Several chains in one mesh: nodes stacked, connectivity offset."""
    refs, conns, lens, off = [], [], [], 0
    for ref, conn, ln in meshes:
        refs.append(ref)
        conns.append(conn + off)
        lens.append(ln)
        off += len(ref)
    return np.concatenate(refs), np.concatenate(conns), np.concatenate(lens)


def element(mesh, section=SQUARE, material=MAT, **kw):
    ref, conn, lens = mesh
    return ANCFCable(ref, conn, lens, section, material, **kw)


def dense(el, Ke):
    """Element matrices (ne, 12, 12) summed into a dense (n, n) matrix."""
    d = el.element_dofs
    flat = (d[:, :, None] * el.n + d[:, None, :]).ravel()
    K = np.bincount(flat, weights=np.asarray(Ke).ravel(), minlength=el.n * el.n)
    return K.reshape(el.n, el.n)


def mass_matrix(el):
    Me = np.einsum("eij,ab->eiajb", el.mass, np.eye(3)).reshape(el.n_elements, 12, 12)
    return dense(el, Me)


def gravity(el, g):
    return el.scatter(np.einsum("ei,a->eia", el.unit_load, np.asarray(g, float)))


def clamp_dofs(node):
    """The 6 coordinates (r, r_x) of a node: the 'full' clamp."""
    return np.arange(6 * node, 6 * node + 6)


def static_solve(el, fixed, load, steps=1, q0=None, tol=1e-13, max_iter=40):
    """Static equilibrium f_int(q) = lam * load, lam = 1/steps ... 1, fixed dofs eliminated.

    Newton with the analytic tangent, converged when the update is below ``tol`` times the
    mesh size (a residual test cannot see below the round-off of EA-sized forces); returns q.
    """
    q = el.ref_nodes.reshape(-1).copy() if q0 is None else q0.copy()
    free = np.setdiff1d(np.arange(el.n), fixed)
    size = np.ptp(el.ref_nodes[:, 0], axis=0).max()
    for lam in np.linspace(0.0, 1.0, steps + 1)[1:]:
        for it in range(max_iter):
            f, Ke, _ = el.global_jacobians(q)
            r = (lam * load - f)[free]
            K = dense(el, Ke)[np.ix_(free, free)]
            dq = np.linalg.solve(K, r)
            q[free] += dq
            if np.abs(dq).max() < tol * size:
                break
        else:
            raise RuntimeError(f"Newton did not converge at load factor {lam}")
    return q


def eigen_frequencies(el, fixed, q=None, count=4):
    """Lowest natural frequencies (Hz) of the system linearised at q (default reference)."""
    q = el.ref_nodes.reshape(-1) if q is None else q
    free = np.setdiff1d(np.arange(el.n), fixed)
    _, Ke, _ = el.global_jacobians(q)
    K = dense(el, Ke)[np.ix_(free, free)]
    M = mass_matrix(el)[np.ix_(free, free)]
    w2 = scipy.linalg.eigh(0.5 * (K + K.T), M, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def observed_order(n, err):
    """log2 of successive error ratios (meshes doubling)."""
    err = np.abs(np.asarray(err, float))
    return np.log(err[:-1] / err[1:]) / np.log(np.asarray(n[1:], float) / np.asarray(n[:-1]))


def elastica_tip_load(k, EA_over_EI_L2=np.inf):
    """Cantilever under a tip force P normal to the clamp direction, P L^2/EI = k.

    The continuum problem this element discretises (Kirchhoff rod, M = EI dtheta/ds0,
    N = EA eps0, ds = (1 + eps0) ds0), integrated by shooting on the clamp curvature;
    ``EA_over_EI_L2 = inf`` is the inextensible elastica of Mattiasson (1981).

    Returns
    -------
    u_over_L, w_over_L, clamp_curvature_times_L : float
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    c = 1.0 / EA_over_EI_L2 if np.isfinite(EA_over_EI_L2) else 0.0   # P/EA = k c (L = EI = 1)

    def rhs(s, y):
        th, kap, x, z = y
        eps = k * c * np.sin(th)
        return [kap, -k * (1 + eps) * np.cos(th), (1 + eps) * np.cos(th), -(1 + eps) * np.sin(th)]

    def end_curvature(k0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    k0 = brentq(lambda k0: end_curvature(k0)[1], 1e-9, k * 1.05, xtol=1e-15, rtol=1e-14)
    th, kap, x, z = end_curvature(k0)
    return 1.0 - x, -z, k0


#: Mattiasson (1981), Int. J. Numer. Meth. Eng. 17, 145-153, Table 1 (elliptic integrals):
#: tip displacements of the inextensible cantilever under a tip load, P L^2/EI -> (u/L, w/L).
MATTIASSON = {1: (0.05643, 0.30172), 2: (0.16064, 0.49346), 5: (0.38763, 0.71379),
              10: (0.55500, 0.81061)}
