"""ANCF 3333: contract, mass, forces and Jacobians against independent references."""

import numpy as np
import pytest

from cable_sim.mechanics.elements.ancf3333 import ANCF3333, INTEGRATION_SCHEMES
from cable_sim.mechanics.elements.base import ForceKernel
from cable_sim.mechanics.section import Section

from tests.mechanics.element_helpers import (
    H, L, RHO, arc_nodes, assemble, beam, chain_connectivity,
                      mass_matrix, material, square, straight_nodes)

CIRCLE = Section("circle", diameter=0.015)


def two_chains(damping=0.0, kernels="numpy", nu=0.3, section=None, integration="default"):
    """Two chains in one mesh: 2 inclined straight elements and 1 curved element."""
    a = straight_nodes(L, 2, axis=(1.0, 0.4, -0.3), width_dir=(0, 1, 1))
    b = arc_nodes(0.2, 1, curvature=4.0)
    b[:, 0] += [0.0, 0.5, 0.0]
    nodes = np.concatenate([a, b])
    conn = np.concatenate([chain_connectivity(2), chain_connectivity(1, first=len(a))])
    lengths = np.array([L / 2, L / 2, 0.2])
    return ANCF3333(nodes, conn, lengths, square() if section is None else section,
                    material(nu), damping=damping, kernels=kernels, integration=integration)


def random_state(el, seed, amp=0.03):
    rng = np.random.default_rng(seed)
    q = el.ref_nodes.reshape(-1) + amp * rng.standard_normal(el.n)
    return q, rng.standard_normal(el.n)


def test_contract_attributes():
    el = two_chains()
    assert el.kind == "ancf3333" and el.vectors == ("r", "r_y", "r_z")
    assert el.nodes_per_element == 3 and el.torsion is True
    assert el.constraint_kinds == {"position", "section", "full"}
    assert list(ANCF3333.node_fractions(4)) == list(np.linspace(0, 1, 9))
    assert (el.n_nodes, el.n_elements, el.coords_per_node, el.n) == (8, 3, 9, 72)
    assert el.element_dofs.shape == (3, 27)
    assert list(el.element_dofs[2, :9]) == list(range(45, 54))
    assert el.mass.shape == (3, 9, 9) and el.unit_load.shape == (3, 9)
    assert el.kernel is None                                 # numpy kernels: no bundle
    assert isinstance(two_chains(kernels="numba").kernel, ForceKernel)
    p = np.random.default_rng(0).standard_normal((5, 3))
    ref = ANCF3333.reference_vectors(p, p, 2 * p, 3 * p)
    assert ref.shape == (5, 3, 3) and np.all(ref[:, 2] == 3 * p)


def test_constructor_validation():
    nodes = straight_nodes(L, 2)
    with pytest.raises(ValueError, match="integration"):
        ANCF3333(nodes, chain_connectivity(2), [0.15, 0.15], square(), material(),
                 integration="selective")
    with pytest.raises(ValueError, match="connectivity"):
        ANCF3333(nodes, chain_connectivity(2) + 1, [0.15, 0.15], square(), material())
    with pytest.raises(ValueError, match="inverted or degenerate"):
        bad = nodes.copy()
        bad[:, 2] *= -1.0                        # left-handed section frame
        ANCF3333(bad, chain_connectivity(2), [0.15, 0.15], square(), material())


@pytest.mark.parametrize("section", [square(), CIRCLE], ids=["square", "circle"])
def test_mass_matrix_total_mass_and_rigid_kinetic_energy(section):
    """Reference: total mass rho A L; rigid spin w about z through the origin (the clamp
    end) of a bar along x: T = 1/2 w^2 rho (A L^3 / 3 + Iz L)."""
    el = beam(4, section=section)
    M = mass_matrix(el)
    m = RHO * section.area * L
    u = np.zeros(el.n)
    u[0::9] = 1.0                                 # unit x translation of every position
    assert u @ M @ u == pytest.approx(m, rel=1e-13)
    assert np.sum(el.unit_load[:, [0, 3, 6]]) == pytest.approx(m, rel=1e-13)
    w = np.array([0.0, 0.0, 2.5])
    qn = el.ref_nodes                            # r -> w x r, gradients rotate likewise
    v = np.cross(w, qn).reshape(-1)
    Jz = RHO * (section.area * L**3 / 3 + section.Iz * L)
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * Jz * w[2] ** 2, rel=1e-12)


@pytest.mark.parametrize("damping", [0.0, 0.01])
@pytest.mark.parametrize("integration", ["reduced", "poisson_split"])
def test_jacobians_match_central_differences(damping, integration):
    """Reference: central differences of the internal force at random deformed states of a
    two-chain mesh (nu = 0.3, damping on and off)."""
    el = two_chains(damping=damping, integration=integration, section=CIRCLE)
    q, v = random_state(el, 1)
    X, V = el.element_vectors(q), el.element_vectors(v)
    f, K, Cd = el.jacobians(X, V)
    h = 1e-6
    for e in range(el.n_elements):
        Kfd, Cfd = np.zeros((27, 27)), np.zeros((27, 27))
        for j in range(27):
            d = np.zeros((9, 3))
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
        if not damping:   # the elastic tangent is symmetric (hyperelastic)
            assert np.max(np.abs(K[e] - K[e].T)) <= 1e-12 * np.max(np.abs(K[e]))


def test_force_is_gradient_of_strain_energy():
    """Reference: central differences of the strain energy (f = dU/dq)."""
    el = two_chains()
    q, _ = random_state(el, 2)
    X = el.element_vectors(q)
    f = el.forces(X)
    h = 1e-7
    for e in range(el.n_elements):
        g = np.zeros(27)
        for j in range(27):
            d = np.zeros((9, 3))
            d.flat[j] = h
            Xp, Xm = X.copy(), X.copy()
            Xp[e] += d
            Xm[e] -= d
            g[j] = (el.strain_energy(Xp)[e] - el.strain_energy(Xm)[e]) / (2 * h)
        np.testing.assert_allclose(g, f[e].ravel(), rtol=0, atol=1e-6 * np.abs(f[e]).max())


@pytest.mark.parametrize("integration", INTEGRATION_SCHEMES)
def test_numba_kernels_equal_numpy_reference(integration):
    """Reference: the numpy path (the documented formulas) on the same random state, a
    two-chain mesh with damping; also the ForceKernel the fused stepper calls."""
    a = two_chains(damping=0.02, kernels="numpy", integration=integration)
    b = two_chains(damping=0.02, kernels="numba", integration=integration)
    assert b.kernels == "numba"
    q, v = random_state(a, 3)
    fa, Ka, Ca = a.global_jacobians(q, v)
    fb, Kb, Cb = b.global_jacobians(q, v)
    np.testing.assert_allclose(fb, fa, rtol=1e-12, atol=1e-12 * np.abs(fa).max())
    np.testing.assert_allclose(Kb, Ka, rtol=1e-12, atol=1e-12 * np.abs(Ka).max())
    np.testing.assert_allclose(Cb, Ca, rtol=1e-12, atol=1e-12 * np.abs(Ca).max())
    np.testing.assert_allclose(b.global_forces(q, v), fa, rtol=1e-12,
                               atol=1e-12 * np.abs(fa).max())
    kf = b.kernel.force(q, v, b.damping)
    np.testing.assert_allclose(kf, fa, rtol=1e-12, atol=1e-12 * np.abs(fa).max())
    # without velocities: elastic only, no damping Jacobian
    f0 = a.global_forces(q)
    np.testing.assert_allclose(b.global_forces(q), f0, rtol=1e-12,
                               atol=1e-12 * np.abs(f0).max())
    np.testing.assert_allclose(b.kernel.force(q, v, 0.0), f0, rtol=1e-12,
                               atol=1e-12 * np.abs(f0).max())
    assert b.global_jacobians(q)[2] is None and a.global_jacobians(q)[2] is None


def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    Kx = np.cross(np.eye(3), axis)
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


def test_reference_and_rigid_motion_are_stress_free():
    """Reference: the reference coordinates define the stress-free shape, curved or not
    (zero strain at arbitrary points, zero force and energy), and Green-Lagrange strain is
    invariant under a rigid rotation + translation (objectivity)."""
    el = two_chains(section=CIRCLE)
    X0 = el.element_vectors(el.ref_nodes.reshape(-1))
    pts = (np.array([0, 1, 2, 2]), np.array([0.0, 0.3, 0.77, 1.0]),
           np.array([0.004, 0.0, -0.005, 0.003]), np.array([-0.003, 0.006, 0.0, 0.004]))
    scale = material(0.3).youngs_modulus * CIRCLE.area
    assert np.max(np.abs(el.strain_at(X0, *pts))) < 1e-14
    assert np.max(np.abs(el.forces(X0))) < 1e-12 * scale
    assert np.max(np.abs(el.strain_energy(X0))) < 1e-20 * scale
    R = _rotation([0.3, -1.0, 0.5], 1.1)
    nodes = el.ref_nodes @ R.T
    nodes[:, 0] += [1.5, -2.0, 0.7]
    X = el.element_vectors(nodes.reshape(-1))
    assert np.max(np.abs(el.strain_at(X, *pts))) < 1e-14
    assert np.max(np.abs(el.forces(X))) < 1e-12 * scale
    assert np.max(np.abs(el.global_forces(nodes.reshape(-1)))) < 1e-12 * scale
    # the section frames rotate with the body
    F0 = el.section_frames_at(X0, pts[0], pts[1])
    np.testing.assert_allclose(el.section_frames_at(X, pts[0], pts[1]), R @ F0, atol=1e-14)


def test_no_spurious_zero_energy_modes():
    """Reference: a free element has exactly the 6 rigid-body zero modes under every
    integration scheme (none from the reduced integration), also when slender."""
    for integration in INTEGRATION_SCHEMES:
        for h in (H, H / 20):
            el = beam(1, length=L / 4, section=square(h=h, w=h), mat=material(0.3),
                      integration=integration)
            _, K, _ = el.global_jacobians(el.ref_nodes.reshape(-1))
            ev = np.linalg.eigvalsh(K[0])
            assert np.sum(np.abs(ev) < 1e-12 * ev.max()) == 6, integration
            assert ev[6] > 1e-6 * ev.max() * (h / H) ** 2, integration


def test_uniform_stretch_strain_and_frames():
    """Reference: uniaxial stretch by s of an inclined bar gives eps_00 = (s^2 - 1)/2 and
    nothing else in the local frame; section frames are (t, n1, n2) of the reference."""
    nodes = straight_nodes(L, 2, axis=(1.0, 0.4, -0.3), width_dir=(0, 1, 1))
    el = ANCF3333(nodes, chain_connectivity(2), [L / 2, L / 2], square(), material(0.0))
    s = 1.01
    q = nodes.copy()
    q[:, 0] = q[0, 0] + s * (q[:, 0] - q[0, 0])
    X = el.element_vectors(q.reshape(-1))
    eps = el.strain_at(X, [0, 1, 1], [0.2, 0.9, 0.5], [0.0, 0.01, -0.01], [0.0, -0.01, 0.01])
    np.testing.assert_allclose(eps[:, 0, 0], 0.5 * (s * s - 1), rtol=1e-12)
    off = eps.copy()
    off[:, 0, 0] = 0
    assert np.max(np.abs(off)) < 1e-14
    op = el.strain_operator([0, 1, 1], [0.2, 0.9, 0.5], [0.0, 0.01, -0.01], [0.0, -0.01, 0.01])
    np.testing.assert_array_equal(op(X), eps)
    frames = el.section_frames_at(X, [0, 1], [0.0, 0.6])
    t = np.array([1.0, 0.4, -0.3]) / np.linalg.norm([1.0, 0.4, -0.3])
    frame = np.stack([t, nodes[0, 1], nodes[0, 2]], axis=1)
    np.testing.assert_allclose(frames, np.broadcast_to(frame, (2, 3, 3)), atol=1e-15)
    # positions: the middle node is at xi = 1/2, fibres offset along r_y, r_z
    pos = el.positions_at(X, [0, 0], [0.5, 1.0], [0.01, 0.0], [0.0, -0.005])
    np.testing.assert_allclose(pos[0], q[1, 0] + 0.01 * q[1, 1], atol=1e-15)
    np.testing.assert_allclose(pos[1], q[2, 0] - 0.005 * q[2, 2], atol=1e-15)


def test_scatter_sums_shared_nodes():
    """Reference: a dense assembly with explicit indexing."""
    el = two_chains()
    fe = np.random.default_rng(5).standard_normal((3, 9, 3))
    ref = np.zeros(el.n)
    for e in range(3):
        ref[el.element_dofs[e]] += fe[e].ravel()
    np.testing.assert_allclose(el.scatter(fe), ref, rtol=1e-15)
    Kd = assemble(el, np.broadcast_to(np.eye(27), (3, 27, 27)))
    assert Kd[9, 9] == 1.0 and Kd[18, 18] == 2.0     # node 2 is shared by elements 0 and 1


def test_kelvin_voigt_damping_is_stiffness_proportional_at_small_strain():
    """Reference: at the reference state S_hat = 0, so d f/d v = tau K exactly and every
    mode of the linearised cantilever has damping ratio tau omega / 2 (Rayleigh, beta =
    tau): checked on the first modes from the state-space eigenvalues."""
    import scipy.linalg
    tau = 2e-4
    el = beam(4, damping=tau, mat=material(0.3))
    q0 = el.ref_nodes.reshape(-1)
    _, K, Cd = el.global_jacobians(q0, np.zeros(el.n))
    np.testing.assert_allclose(Cd, tau * K, rtol=0, atol=1e-14 * np.abs(tau * K).max())
    free = np.arange(9, el.n)
    Kf = assemble(el, K)[np.ix_(free, free)]
    Cf = assemble(el, Cd)[np.ix_(free, free)]
    Mf = mass_matrix(el)[np.ix_(free, free)]
    m = len(free)
    A = np.block([[np.zeros((m, m)), np.eye(m)],
                  [-np.linalg.solve(Mf, Kf), -np.linalg.solve(Mf, Cf)]])
    lam = scipy.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))][:4]
    omega = np.abs(lam)                      # undamped frequency for proportional damping
    zeta = -lam.real / omega
    np.testing.assert_allclose(zeta, tau * omega / 2, rtol=1e-6)


def test_assumed_strain_output():
    """Reference: the pointwise strain.  The assumed strain of the reduced components is
    their linear interpolant through the fibre's two Gauss points: equal to the pointwise
    strain at those points (all components) and, for the exactly integrated components,
    everywhere; linear in xi between them."""
    el = two_chains(section=CIRCLE)                       # "reduced", curved chain included
    q, _ = random_state(el, 7, amp=0.01)
    X = el.element_vectors(q)
    xg = 0.5 + np.array([-0.5, 0.5]) / np.sqrt(3.0)
    e = np.array([0, 1, 2, 2])
    y, z = np.array([0.003, 0.0, -0.002, 0.001]), np.array([0.0, 0.004, 0.002, -0.005])
    for x in xg:
        xi = np.full(4, x)
        np.testing.assert_allclose(el.strain_at(X, e, xi, y, z),
                                   el.strain_at(X, e, xi, y, z, assumed=False), atol=1e-15)
    xi = np.array([0.0, 0.35, 0.9, 1.0])
    a, p = el.strain_at(X, e, xi, y, z), el.strain_at(X, e, xi, y, z, assumed=False)
    exact = np.ones((3, 3), bool)
    exact[0, :] = exact[:, 0] = False
    np.testing.assert_array_equal(a[:, exact], p[:, exact])
    g = [el.strain_at(X, e, np.full(4, x), y, z) for x in xg]
    lin = g[0] + (g[1] - g[0]) * ((xi - xg[0]) / (xg[1] - xg[0]))[:, None, None]
    np.testing.assert_allclose(a[:, ~exact], lin[:, ~exact], atol=1e-15)
    ps = two_chains(section=CIRCLE, integration="poisson_split")
    np.testing.assert_array_equal(ps.strain_at(X, e, xi, y, z),
                                  ps.strain_at(X, e, xi, y, z, assumed=False))
