"""ANCF 3243 element: mass matrix, forces and Jacobians against independent references."""

import numpy as np
import pytest

from tests.helpers import E, G, H, L, W, paper_cable


def _element(n=3, damping=0.0, kernels="numpy", E_=E, G_=G, integration="poisson_split"):
    return paper_cable(n, E_=E_, G_=G_, damping=damping, kernels=kernels,
                       integration=integration, axis=(1.0, 0.4, -0.3),
                       width_direction=(0, 1, 1)).element


def test_mass_matrix_total_mass_and_rigid_kinetic_energy():
    """Reference: total mass rho*A*L; kinetic energy of a rigid rotation = 1/2 w.J.w."""
    cab = paper_cable(4)
    RHO = cab.element.density  # the paper's 4200 kg/m^3
    m = RHO * W * H * L
    assert cab.total_mass == pytest.approx(m, rel=1e-13)
    # Rigid spin w about z through the origin: r_dot = w x r, gradients rotate likewise.
    w = np.array([0.0, 0.0, 2.5])
    qn = cab.q_ref.reshape(-1, 4, 3)
    v = np.cross(w, qn).reshape(-1)
    # Exact inertia of the bar about its end, z axis: m (L^2/3 + W^2/12).
    Jz = m * (L**2 / 3 + W**2 / 12)
    assert 0.5 * v @ cab.mass_dense() @ v == pytest.approx(0.5 * Jz * w[2] ** 2, rel=1e-12)


@pytest.mark.parametrize("damping", [0.0, 0.01])
@pytest.mark.parametrize("nu", [0.0, 0.3])
def test_jacobians_match_central_differences(damping, nu):
    """Reference: central finite differences of the internal force at random deformed states."""
    el = _element(damping=damping, G_=E / (2 * (1 + nu)))
    rng = np.random.default_rng(1)
    q = el.ref_nodes.reshape(-1) + 0.05 * rng.standard_normal(el.ref_nodes.size)
    v = rng.standard_normal(q.size)
    X, V = el.element_vectors(q), el.element_vectors(v)
    f, K, Cd = el.jacobians(X, V)
    h = 1e-6
    for e in range(el.n_elements):
        Kfd, Cfd = np.zeros((24, 24)), np.zeros((24, 24))
        for j in range(24):
            d = np.zeros((8, 3))
            d.flat[j] = h
            Xp, Xm = X.copy(), X.copy()
            Xp[e] += d
            Xm[e] -= d
            Kfd[:, j] = (el.forces(Xp, V)[e] - el.forces(Xm, V)[e]).ravel() / (2 * h)
            Vp, Vm = V.copy(), V.copy()
            Vp[e] += d
            Vm[e] -= d
            Cfd[:, j] = (el.forces(X, Vp)[e] - el.forces(X, Vm)[e]).ravel() / (2 * h)
        assert np.max(np.abs(K[e] - Kfd)) <= 1e-7 * np.max(np.abs(K[e]))
        if damping:
            assert np.max(np.abs(Cd[e] - Cfd)) <= 1e-7 * np.max(np.abs(Cd[e]))
        else:
            assert Cd is None


def test_force_is_gradient_of_strain_energy():
    """Reference: central differences of the strain energy (Eq. 5: Q = -dU/de)."""
    el = _element(G_=E / 2.6)
    rng = np.random.default_rng(2)
    X = el.element_vectors(el.ref_nodes.reshape(-1) + 0.03 * rng.standard_normal(el.ref_nodes.size))
    f = el.forces(X)
    h = 1e-7
    for j in range(24):
        d = np.zeros((8, 3))
        d.flat[j] = h
        Xp, Xm = X.copy(), X.copy()
        Xp[1] += d
        Xm[1] -= d
        g = (el.strain_energy(Xp)[1] - el.strain_energy(Xm)[1]) / (2 * h)
        assert g == pytest.approx(f[1].flat[j], rel=1e-6, abs=1e-6 * np.abs(f[1]).max())


def test_numba_kernels_equal_numpy_reference():
    """Reference: the numpy path (the documented formulas) on the same random state."""
    a, b = _element(damping=0.02, kernels="numpy"), _element(damping=0.02, kernels="numba")
    rng = np.random.default_rng(3)
    q = a.ref_nodes.reshape(-1) + 0.05 * rng.standard_normal(a.ref_nodes.size)
    v = rng.standard_normal(q.size)
    fa, Ka, Ca = a.global_jacobians(q, v)
    fb, Kb, Cb = b.global_jacobians(q, v)
    assert b.kernels == "numba"
    np.testing.assert_allclose(fb, fa, rtol=1e-12, atol=1e-9 * np.abs(fa).max())
    np.testing.assert_allclose(Kb, Ka, rtol=1e-12, atol=1e-10 * np.abs(Ka).max())
    np.testing.assert_allclose(Cb, Ca, rtol=1e-12, atol=1e-10 * np.abs(Ca).max())
    np.testing.assert_allclose(b.global_forces(q, v), fa, rtol=1e-12,
                               atol=1e-9 * np.abs(fa).max())


def test_reference_shape_is_stress_free_even_when_curved():
    """Reference: the reference coordinates define the stress-free shape (zero force)."""
    el = paper_cable(4, curvature=5.0).element
    X = el.element_vectors(el.ref_nodes.reshape(-1))
    assert np.max(np.abs(el.forces(X))) < 1e-9 * E * W * H
    eps = el.strain_at(X, np.arange(4), np.full(4, 0.3), np.full(4, 0.005), np.full(4, -0.01))
    assert np.max(np.abs(eps)) < 1e-12


def test_rigid_motion_produces_no_strain():
    """Reference: Green-Lagrange strain is invariant under rigid rotation + translation."""
    el = _element()
    th = 0.7
    R = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    nodes = el.ref_nodes.copy()
    nodes = nodes @ R.T
    nodes[:, 0] += [1.0, -2.0, 0.5]
    X = el.element_vectors(nodes.reshape(-1))
    assert np.max(np.abs(el.forces(X))) < 1e-7
    eps = el.strain_at(X, [0, 1, 2], [0.0, 0.5, 1.0], [0.01, 0, -0.01], [0.01, -0.01, 0])
    assert np.max(np.abs(eps)) < 1e-13


def test_uniform_stretch_strain_and_axial_stress():
    """Reference: uniaxial stretch by factor s gives eps_11 = (s^2 - 1)/2 (nu = 0)."""
    el = _element(n=2)
    s = 1.01
    nodes = el.ref_nodes.copy()
    t = nodes[0, 1]
    nodes[:, 0] = nodes[0, 0] + s * (nodes[:, 0] - nodes[0, 0])
    nodes[:, 1] = s * t
    X = el.element_vectors(nodes.reshape(-1))
    eps = el.strain_at(X, [0, 1], [0.2, 0.9], [0.0, 0.01], [0.0, -0.01])
    np.testing.assert_allclose(eps[:, 0, 0], 0.5 * (s * s - 1), rtol=1e-12)
    off = eps.copy()
    off[:, 0, 0] = 0
    assert np.max(np.abs(off)) < 1e-14
