"""Verification of the ANCF cable element; every test names its reference.

Run: /work/main/.venv/bin/python -m pytest -q /work/helpers/ancf_cable/tests -s  (-s prints
the error tables).
"""

import numpy as np
import pytest

from tests.mechanics.cable_helpers import (
    ANCFCable, E, H, L, MAT, MATTIASSON, RHO, SQUARE, W, Section, arc, chains,
                      clamp_dofs, eigen_frequencies, elastica_tip_load, element, gravity,
                      mass_matrix, observed_order, static_solve, straight)

RECT = Section("rectangle", width=0.03, height=0.01)     # Iz / Iy = 9
CIRCLE = Section("circle", diameter=0.02)
SLENDER = Section("rectangle", width=0.003, height=0.003)   # L/h = 100 (membrane locking test)


def rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def rotate(q, R, origin=np.zeros(3)):
    """Rigid rotation of nodal coordinates (r about origin, r_x as a direction)."""
    qn = q.reshape(-1, 2, 3).copy()
    qn[:, 0] = (qn[:, 0] - origin) @ R.T + origin
    qn[:, 1] = qn[:, 1] @ R.T
    return qn.reshape(-1)


def deformed(el, rng, scale=0.02):
    q0 = el.ref_nodes.reshape(-1)
    return q0 + scale * np.abs(q0).max() * rng.standard_normal(q0.shape)


#: two-chain meshes: name -> (mesh builder, section)
MESHES = {
    "straight, square (frame-free)":
        (lambda: chains(straight(3), straight(2, origin=(0, 1, 0), axis=(0, 1, 1))), SQUARE),
    "straight, 3:1 rectangle (framed)":
        (lambda: chains(straight(3), straight(2, origin=(0, 1, 0), axis=(1, 1, 0))), RECT),
    "arc + straight, circle (mixed)":
        (lambda: chains(arc(4, 0.3, 3.0), straight(2, origin=(0, -1, 0))), CIRCLE),
}


# --- mass ------------------------------------------------------------------------------------

def test_mass_matrix_total_mass_and_rigid_rotation_kinetic_energy():
    """Reference: total mass rho A L; kinetic energy of a rigid rotation about the clamp
    1/2 omega^2 rho A L^3 / 3 (no rotary inertia in cable theory); both exact (the Hermite
    basis reproduces linear fields, the 5-point rule integrates N N^T exactly)."""
    el = element(straight(5))
    M = mass_matrix(el)
    ux = np.zeros(el.n)
    ux[0::6] = 1.0
    assert ux @ M @ ux == pytest.approx(RHO * W * H * L, rel=1e-13)
    assert np.allclose(el.unit_load.sum(axis=1), RHO * W * H * el.lengths, rtol=1e-13)
    omega = 2.0
    q = el.ref_nodes.reshape(-1, 2, 3)
    w = np.array([0.0, 0.0, omega])
    v = np.stack([np.cross(w, q[:, 0]), np.cross(w, q[:, 1])], 1).reshape(-1)
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * omega**2 * RHO * W * H * L**3 / 3, rel=1e-13)


# --- Jacobians -------------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(MESHES))
@pytest.mark.parametrize("damping", [0.0, 0.01])
def test_jacobians_match_central_differences(name, damping):
    """Reference: central differences of the numpy ``forces`` (step 1e-6), random deformed
    states and velocities, several chains; error relative to the largest entry."""
    rng = np.random.default_rng(11)
    mesh, sec = MESHES[name]
    el = element(mesh(), section=sec, damping=damping, kernels="numpy")
    q = deformed(el, rng)
    v = rng.standard_normal(el.n)
    X, V = el.element_vectors(q), el.element_vectors(v)
    _, K, Cd = el.jacobians(X, V)
    h = 1e-6
    Kfd, Cfd = np.zeros_like(K), np.zeros_like(K)
    for j in range(12):
        dX = np.zeros((el.n_elements, 12))
        dX[:, j] = h
        dX = dX.reshape(-1, 4, 3)
        Kfd[:, :, j] = ((el.forces(X + dX, V) - el.forces(X - dX, V)) / (2 * h)).reshape(-1, 12)
        Cfd[:, :, j] = ((el.forces(X, V + dX) - el.forces(X, V - dX)) / (2 * h)).reshape(-1, 12)
    assert np.abs(K - Kfd).max() < 1e-6 * np.abs(K).max()
    if damping == 0.0:
        assert Cd is None
    else:
        assert np.abs(Cd - Cfd).max() < 1e-6 * np.abs(Cd).max()


@pytest.mark.parametrize("name", list(MESHES))
def test_elastic_force_is_gradient_of_strain_energy(name):
    """Reference: central differences of ``strain_energy`` (the force is conservative)."""
    rng = np.random.default_rng(3)
    mesh, sec = MESHES[name]
    el = element(mesh(), section=sec, kernels="numpy")
    X = el.element_vectors(deformed(el, rng))
    f = el.forces(X).reshape(-1, 12)
    h = 1e-6
    g = np.zeros_like(f)
    for j in range(12):
        dX = np.zeros((el.n_elements, 12))
        dX[:, j] = h
        dX = dX.reshape(-1, 4, 3)
        g[:, j] = (el.strain_energy(X + dX) - el.strain_energy(X - dX)) / (2 * h)
    assert np.abs(g - f).max() < 1e-6 * np.abs(f).max()


def test_damping_is_stiffness_proportional_at_the_reference():
    """Reference: Kelvin-Voigt on both strain measures linearised at a stress-free state is
    stiffness-proportional Rayleigh damping, Cd = tau K (straight and curved references)."""
    for mesh, sec in [(straight(4), SQUARE), (arc(4, 0.3, 3.0), CIRCLE), (straight(3), RECT)]:
        el = element(mesh, section=sec, damping=0.01, kernels="numpy")
        q = el.ref_nodes.reshape(-1)
        _, K, Cd = el.global_jacobians(q, np.zeros(el.n))
        assert np.abs(Cd - 0.01 * K).max() < 1e-12 * np.abs(Cd).max()


# --- numba == numpy --------------------------------------------------------------------------

@pytest.mark.parametrize("integration", ["reduced", "full"])
@pytest.mark.parametrize("name", list(MESHES))
def test_numba_kernels_equal_numpy_reference(name, integration):
    """Reference: the numpy path, to 1e-12 of the largest entry (forces, Jacobians, the
    ForceKernel), with and without damping, several chains."""
    rng = np.random.default_rng(5)
    mesh, sec = MESHES[name]
    for tau in (0.0, 0.01):
        en = element(mesh(), section=sec, damping=tau, kernels="numpy", integration=integration)
        eb = element(mesh(), section=sec, damping=tau, kernels="numba", integration=integration)
        assert eb.kernels == "numba" and eb.kernel is not None
        q = deformed(en, rng)
        v = rng.standard_normal(en.n)
        for vv in (None, v):
            fn, Kn, Cn = en.global_jacobians(q, vv)
            fb, Kb, Cb = eb.global_jacobians(q, vv)
            s = np.abs(fn).max()
            assert np.abs(eb.global_forces(q, vv) - fn).max() < 1e-12 * s
            assert np.abs(fb - fn).max() < 1e-12 * s
            assert np.abs(Kb - Kn).max() < 1e-12 * np.abs(Kn).max()
            assert (Cn is None) == (Cb is None)
            if Cn is not None:
                assert np.abs(Cb - Cn).max() < 1e-12 * np.abs(Cn).max()
        kf = eb.kernel.force(q, v, tau)
        assert np.abs(kf - en.global_forces(q, v)).max() < 1e-12 * np.abs(kf).max()


# --- stress-free references, objectivity ------------------------------------------------------

@pytest.mark.parametrize("mesh, sec", [(straight(4), SQUARE), (straight(4), RECT),
                                       (arc(6, 0.3, 4.0), CIRCLE), (arc(6, 0.3, 4.0), RECT)])
def test_reference_is_stress_free_and_rigid_motion_strain_free(mesh, sec):
    """Reference: zero force and energy in the reference (straight and curved) and after a
    rigid motion.  Straight reference: any rotation.  Curved (planar) reference: a rotation
    about the plane's normal, the rotations this twist-free frame can follow exactly (one with
    a component about a tangent is not: NOTES.md, 'objectivity'); plus a translation."""
    el = element(mesh, section=sec, kernels="numpy")
    q0 = el.ref_nodes.reshape(-1)
    EI = E * min(sec.Iy, sec.Iz)
    fscale = EI / (0.3 / len(mesh[2])) ** 2
    straight_ref = np.allclose(mesh[0][:, 1], mesh[0][0, 1])
    rots = ([rotation(a, 1.1) for a in [(0.3, -0.5, 0.8), (1, 0, 0), (0, 0, 1)]] if straight_ref
            else [rotation((0, 1, 0), 1.1), rotation((0, 1, 0), -2.5)])
    for q in [q0] + [rotate(q0, R, origin=np.array([0.1, 0.2, 0.3])) for R in rots]:
        for shift in (0.0, 1.7):
            qq = q.copy()
            qq.reshape(-1, 2, 3)[:, 0] += shift
            for kern in ("numpy", "numba"):
                e2 = element(mesh, section=sec, kernels=kern)
                assert np.abs(e2.global_forces(qq)).max() < 1e-9 * fscale
            X = el.element_vectors(qq)
            assert np.abs(el.strain_energy(X)).max() < 1e-20 * fscale * L
            ne = el.n_elements
            eps = el.strain_at(X, np.arange(ne), np.full(ne, 0.3), np.full(ne, sec.extent_y),
                               np.full(ne, sec.extent_z))
            assert np.abs(eps).max() < 1e-12


def test_strain_energy_of_a_deformed_straight_cable_is_objective():
    """Reference: frame indifference, U(Q x + c) = U(x) and f(Q x) = Q f(x), for any rigid
    rotation of a deformed state (isotropic section, straight reference: the frame-free
    energy 1/2 EI |k|^2 needs no section frame)."""
    rng = np.random.default_rng(8)
    el = element(straight(4), section=CIRCLE, kernels="numpy")
    q = deformed(el, rng, 0.05)
    R = rotation((0.2, 0.9, -0.4), 2.3)
    qr = rotate(q, R, origin=np.array([0.05, -0.1, 0.2]))
    U, Ur = el.strain_energy(el.element_vectors(q)), el.strain_energy(el.element_vectors(qr))
    assert np.allclose(U, Ur, rtol=1e-11, atol=0)
    f, fr = el.global_forces(q).reshape(-1, 3), el.global_forces(qr).reshape(-1, 3)
    assert np.abs(fr - f @ R.T).max() < 1e-10 * np.abs(f).max()


# --- static cantilever: small deflection -----------------------------------------------------

def _clamp_strain(el, q, z):
    """Top-fibre strain at the clamp node (element 0, xi = 0, y = 0, z)."""
    return el.strain_at(el.element_vectors(q), [0], [0.0], [0.0], [z])[0, 0, 0]


def test_cantilever_gravity_and_tip_load_convergence():
    """References: tip deflection q L^4 / (8 EI) and P L^3 / (3 EI); clamp top-fibre strain
    (q L^2 / 2)(h/2)/EI and P L (h/2)/EI.  Loads small (w/L ~ 1e-5) so that geometric
    nonlinearity (relative (w/L)^2) is below the discretisation error.

    Hermite cubics are nodally exact for Euler-Bernoulli beams (the Green's function is a
    cubic), so both tip deflections sit at the round-off floor for every mesh, and the tip
    load's linear moment is reproduced exactly.  Under gravity the element's curvature is the
    L2 projection of the quadratic moment on linears, so the clamp strain has the error
    -h^2/(6 L^2) exactly: order 2."""
    EI, A = E * W * H**3 / 12, W * H
    ns = [2, 4, 8, 16]
    rows = []
    for n in ns:
        el = element(straight(n))
        g = 9.81e-3
        qd = RHO * A * g
        qg = static_solve(el, clamp_dofs(0), gravity(el, [0, 0, -g]))
        P = 1e-3
        load = np.zeros(el.n)
        load[6 * n + 2] = -P
        qt = static_solve(el, clamp_dofs(0), load)
        rows.append((n, -qg[6 * n + 2] / (qd * L**4 / (8 * EI)) - 1,
                     _clamp_strain(el, qg, H / 2) / (qd * L**2 / 2 * (H / 2) / EI) - 1,
                     -qt[6 * n + 2] / (P * L**3 / (3 * EI)) - 1,
                     _clamp_strain(el, qt, H / 2) / (P * L * (H / 2) / EI) - 1))
    r = np.array(rows)
    order = observed_order(ns, r[:, 2])
    print("\n  n | gravity: tip w     clamp eps  | tip load: tip w     clamp eps")
    for row in rows:
        print(f"  {row[0]:2d} | {row[1]:+.2e}   {row[2]:+.3e} | {row[3]:+.2e}   {row[4]:+.2e}")
    print("  observed order, gravity clamp strain:", np.round(order, 3),
          "(tip deflections and tip-load strain: exact, at the 1e-10 floor)")
    assert np.abs(r[:, [1, 3, 4]]).max() < 1e-8
    assert np.allclose(r[:, 2], -1.0 / (6.0 * np.asarray(ns, float) ** 2), rtol=1e-5, atol=0)
    assert np.allclose(order, 2.0, atol=1e-4)


def test_position_tangent_clamp_frees_the_stretch_that_a_full_clamp_holds():
    """Reference: axial tip force P: eps0 = P / (EA) everywhere, also at the clamp, when the
    clamp holds r and the direction of r_x (dofs r_x.y, r_x.z for a cable along x: the two
    dot products of r_x with u1, u2 perpendicular to the installed tangent); the 'full' clamp
    also holds |r_x| and forces eps0 = 0 at the clamp node.  Transverse bending is the same."""
    n, P, EA = 4, 50.0, E * W * H
    el = element(straight(n))
    load = np.zeros(el.n)
    load[6 * n] = P
    tangent = np.array([0, 1, 2, 4, 5])
    qt = static_solve(el, tangent, load)
    qf = static_solve(el, clamp_dofs(0), load)
    assert _clamp_strain(el, qt, 0.0) == pytest.approx(P / EA, rel=1e-9)
    assert _clamp_strain(el, qf, 0.0) == pytest.approx(0.0, abs=1e-15)
    assert qt[6 * n] - L == pytest.approx(P * L / EA, rel=1e-9)
    load = np.zeros(el.n)
    load[6 * n + 2] = -1e-3
    wt = static_solve(el, tangent, load)[6 * n + 2]
    wf = static_solve(el, clamp_dofs(0), load)[6 * n + 2]
    assert wt == pytest.approx(wf, rel=1e-9)


def test_clamp_moment_from_the_reaction_is_exact():
    """Reference: moment equilibrium of the whole cantilever, M(0) = q L^2 / 2 under gravity.
    The clamp's generalized reaction on r_x, R = f_int - f_ext at those dofs, gives the moment
    |r_x| t x R exactly on any mesh, whereas kappa(0) converges as h^2 (the integrator's route
    to a superconvergent clamp strain, NOTES.md)."""
    A = W * H
    for n in (1, 2, 3):
        el = element(straight(n))
        g = 9.81e-3       # small: the reference is the linear (undeformed-arm) moment
        fe = gravity(el, [0, 0, -g])
        q = static_solve(el, clamp_dofs(0), fe)
        R = el.global_forces(q)[3:6] - fe[3:6]
        M = np.linalg.norm(q[3:6]) * np.cross(q[3:6] / np.linalg.norm(q[3:6]), R)
        assert abs(M[1]) == pytest.approx(RHO * A * g * L**2 / 2, rel=1e-9)


# --- large deflection ------------------------------------------------------------------------

def test_mattiasson_large_deflection():
    """Reference: Mattiasson (1981), tip displacements u/L, w/L of a cantilever under a tip
    load P L^2/EI = 1, 2, 5, 10 (values in _helpers.MATTIASSON, reproduced to 6e-5 by our own
    elastica shooting); the clamp strain against the exact clamp moment P x_tip.

    Slender section (L/h = 100, EA L^2/EI = 1.2e5) so that the axial strain (< 1e-4) is near
    the inextensible limit; the errors against the extensible elastica that this element
    discretises are printed too (they isolate the discretisation error)."""
    EI = E * SLENDER.Iy
    ea = E * SLENDER.area * L**2 / EI
    ks = [1, 2, 5, 10]
    ref = {k: elastica_tip_load(k, ea) for k in ks}
    for k in ks:
        u, w, _ = elastica_tip_load(k)
        assert u == pytest.approx(MATTIASSON[k][0], rel=6e-5)
        assert w == pytest.approx(MATTIASSON[k][1], rel=6e-5)
    ns = [2, 4, 8, 16]
    err = np.zeros((len(ns), len(ks), 3))
    errM = np.zeros((len(ns), len(ks), 2))
    for i, n in enumerate(ns):
        el = element(straight(n), section=SLENDER)
        q = None
        for j, k in enumerate(ks):
            P = k * EI / L**2
            load = np.zeros(el.n)
            load[6 * n + 2] = -P
            q = static_solve(el, clamp_dofs(0), load, steps=4, q0=q)
            u, w = 1 - q[6 * n] / L, -q[6 * n + 2] / L
            eps = _clamp_strain(el, q, SLENDER.extent_z)
            eps_ref = ref[k][2] / L * SLENDER.extent_z
            err[i, j] = (u / ref[k][0] - 1, w / ref[k][1] - 1, eps / eps_ref - 1)
            errM[i, j] = (u / MATTIASSON[k][0] - 1, w / MATTIASSON[k][1] - 1)
    print("\n  errors against the extensible elastica (and Mattiasson's table), default scheme")
    print("   n  P L^2/EI:   u/L          w/L          clamp eps     | Mattiasson u/L, w/L")
    for i, n in enumerate(ns):
        for j, k in enumerate(ks):
            print(f"  {n:2d}  {k:4d}      {err[i, j, 0]:+.2e}    {err[i, j, 1]:+.2e}    "
                  f"{err[i, j, 2]:+.2e}     | {errM[i, j, 0]:+.1e}  {errM[i, j, 1]:+.1e}")
    for j, k in enumerate(ks):
        o = [np.round(observed_order(ns, err[:, j, c]), 2) for c in range(3)]
        print(f"  observed orders, P L^2/EI = {k}: u {o[0]} w {o[1]} clamp eps {o[2]}")
    assert np.abs(err[-1, :, :2]).max() < 2e-5      # 16 elements: tip displacements
    assert np.abs(err[-1, :, 2]).max() < 5e-3       # 16 elements: clamp strain
    assert np.abs(err[1, :, :2]).max() < 1e-3       # 4 elements
    assert np.abs(errM[-1]).max() < 1.5e-4          # the literature's 5 digits


def test_reduced_axial_integration_removes_membrane_locking():
    """Reference: the extensible elastica at P L^2/EI = 5, slender cable (L/h = 100), 4
    elements: 5-point Gauss on the axial term ('full') locks (tip several 0.1 % off, clamp
    strain 10+ % low), the default 3-point Lobatto does not."""
    EI = E * SLENDER.Iy
    u_ref, w_ref, k0 = elastica_tip_load(5, E * SLENDER.area * L**2 / EI)
    out = {}
    for integ in ("reduced", "full"):
        el = element(straight(4), section=SLENDER, integration=integ)
        load = np.zeros(el.n)
        load[6 * 4 + 2] = -5 * EI / L**2
        q = static_solve(el, clamp_dofs(0), load, steps=5)
        out[integ] = (-q[6 * 4 + 2] / L / w_ref - 1,
                      _clamp_strain(el, q, SLENDER.extent_z) / (k0 / L * SLENDER.extent_z) - 1)
    assert abs(out["reduced"][0]) < 1e-3 and abs(out["reduced"][1]) < 0.02
    assert out["full"][0] < -5e-3 and out["full"][1] < -0.1


# --- dynamics --------------------------------------------------------------------------------

def test_first_bending_frequency():
    """Reference: Euler-Bernoulli cantilever, f1 = (1.8751^2 / 2 pi) sqrt(EI / (rho A L^4))."""
    EI, A = E * W * H**3 / 12, W * H
    f_ref = 1.8751041**2 / (2 * np.pi) * np.sqrt(EI / (RHO * A * L**4))
    errs = []
    for n in (2, 4, 8):
        f = eigen_frequencies(element(straight(n)), clamp_dofs(0), count=2)
        assert f[1] == pytest.approx(f[0], rel=1e-9)       # square: both planes alike
        errs.append(f[0] / f_ref - 1)
    print("\n  first bending frequency error, n = 2, 4, 8:", np.array(errs))
    assert 0 < errs[-1] < 1e-5 and errs[0] < 1e-3


# --- anisotropic section -----------------------------------------------------------------------

def test_rectangle_bends_with_Iy_about_width_and_Iz_about_height():
    """Reference: a 3:1 rectangle (width 0.03 along y, height 0.01 along z): tip load along
    z deflects P L^3/(3 E Iy), Iy = w h^3/12, with top-fibre (z = h/2) clamp strain
    P L (h/2) / (E Iy); along y P L^3/(3 E Iz), Iz = h w^3/12, side fibre (y = w/2) strain
    P L (w/2) / (E Iz) (sign: the side towards the load is shortened); frequencies in the
    ratio sqrt(Iz/Iy) = 3.  The cable runs along world z with its width along world x,
    so the section frame is not the world's."""
    n, P = 4, 1e-3
    w_, h_ = RECT.width, RECT.height
    Iy, Iz = w_ * h_**3 / 12, h_ * w_**3 / 12
    mesh = straight(n, axis=(0, 0, 1))
    wd = np.tile([1.0, 0.0, 0.0], (n + 1, 1))
    ref, conn, lens = mesh
    el = ANCFCable(ref, conn, lens, RECT, MAT, width_directions=wd)
    frames = el.section_frames_at(el.element_vectors(ref.reshape(-1)), [0], [0.0])[0]
    t, e1, e2 = frames[:, 0], frames[:, 1], frames[:, 2]
    assert np.allclose(t, [0, 0, 1]) and np.allclose(e1, [1, 0, 0]) and np.allclose(e2, [0, 1, 0])
    for direction, I, d, y, z in [(e2, Iy, h_ / 2, 0.0, h_ / 2), (e1, Iz, w_ / 2, w_ / 2, 0.0)]:
        load = np.zeros(el.n)
        load[6 * n: 6 * n + 3] = P * direction
        q = static_solve(el, clamp_dofs(0), load)
        defl = q[6 * n: 6 * n + 3] @ direction
        assert defl == pytest.approx(P * L**3 / (3 * E * I), rel=1e-8)
        eps = el.strain_at(el.element_vectors(q), [0], [0.0], [y], [z])[0, 0, 0]
        assert eps == pytest.approx(-P * L * d / (E * I), rel=1e-8)
    f = eigen_frequencies(el, clamp_dofs(0), count=2)
    assert f[1] / f[0] == pytest.approx(np.sqrt(Iz / Iy), rel=1e-9)


# --- outputs ---------------------------------------------------------------------------------

def test_strain_frames_and_positions_in_pure_bending():
    """Reference: a straight cable mapped onto a circle of curvature c (arc length kept):
    fibre strain -c z on the height axis (bending about y: k points to the centre, +z at the
    start), frames orthonormal and right-handed (t, e1, e2), and material points off the axis
    at r + y e1 + z e2; a uniform stretch lam gives eps0 = lam - 1 in every fibre."""
    n, c = 6, 2.0
    el = element(straight(n))
    q = arc(n, L, c)[0].reshape(-1)
    X = el.element_vectors(q)
    e = np.repeat(np.arange(n), 3)
    xi = np.tile([0.0, 0.37, 1.0], n)
    z = np.full(len(e), H / 2)
    eps = el.strain_at(X, e, xi, np.zeros(len(e)), z)
    assert np.allclose(eps[:, 0, 0], -c * H / 2, rtol=2e-3)   # Hermite arc, c h = 0.1
    F = el.section_frames_at(X, e, xi)
    assert np.allclose(np.einsum("nki,nkj->nij", F, F), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(F), 1.0)
    p = el.positions_at(X, e, xi, 0.004, H / 2)
    assert np.allclose(p, el.positions_at(X, e, xi) + 0.004 * F[:, :, 1] + H / 2 * F[:, :, 2])
    lam = 1.003
    qs = el.ref_nodes.copy()
    qs[:, 0] *= lam
    qs[:, 1] *= lam
    eps = el.strain_operator(e, xi, np.full(len(e), W / 2), z)(el.element_vectors(qs.reshape(-1)))
    assert np.allclose(eps[:, 0, 0], lam - 1, rtol=1e-12)
    assert np.abs(eps[:, 1:, :]).max() == 0.0 and np.abs(eps[:, 0, 1:]).max() == 0.0


def test_contract_sizes_and_helpers():
    """Reference: ELEMENT_INTERFACE.md (sizes, dof order, reference vectors, scatter)."""
    mesh = chains(straight(3), straight(2, origin=(0, 1, 0)))
    el = element(mesh)
    assert (el.kind, el.vectors, el.nodes_per_element, el.torsion) == (
        "ancf_cable", ("r", "r_x"), 2, False)
    assert el.constraint_kinds == {"position", "tangent", "full"}
    assert (el.n_nodes, el.n_elements, el.coords_per_node, el.n) == (7, 5, 6, 42)
    assert el.element_dofs.shape == (5, 12) and el.element_dofs[3, 0] == 24
    assert el.mass.shape == (5, 4, 4) and el.unit_load.shape == (5, 4)
    assert np.allclose(ANCFCable.node_fractions(4), [0, 0.25, 0.5, 0.75, 1])
    p = np.random.default_rng(0).standard_normal((3, 3))
    t = np.array([[2.0, 0, 0], [0, 1, 0], [0, 0, 3]])
    rv = ANCFCable.reference_vectors(p, t, None, None)
    assert rv.shape == (3, 2, 3) and np.allclose(rv[:, 1], np.eye(3)) and np.allclose(rv[:, 0], p)
    fe = np.ones((5, 4, 3))
    s = el.scatter(fe)
    assert s.sum() == 60 and s[6 * 1] == 2 and s[6 * 3] == 1 and s[6 * 4] == 1


@pytest.mark.parametrize("end", [0, 1])
def test_end_strain_from_reaction_is_exact_in_statics(end):
    """Reference: statics, top-fibre clamp strain (q L^2 / 2)(h/2)/EI of a cantilever under
    gravity clamped at its first node (end 0) or its last node (end 1; the sign of the
    reaction's moment flips), on 1 to 3 elements, where ``strain_at`` is off by -1/(6 n^2);
    a 3:1 rectangle bending about both axes checks the two components."""
    for sec, gdir in [(SQUARE, (0, 0, -1)), (RECT, (0, -0.6, -0.8))]:
        A = sec.area
        for n in (1, 2, 3):
            el = element(straight(n), section=sec)
            node = 0 if end == 0 else n
            g = 9.81e-3 * np.asarray(gdir, float)
            fe = gravity(el, g)
            q = static_solve(el, clamp_dofs(node), fe)
            R = (el.global_forces(q) - fe)[6 * node + 3: 6 * node + 6]
            X = el.element_vectors(q)
            e = 0 if end == 0 else n - 1
            for y, z, I, gc in [(0.0, sec.extent_z, sec.Iy, g[2]),
                                (sec.extent_y, 0.0, sec.Iz, g[1])]:
                if gc == 0.0:
                    continue
                exact = RHO * A * abs(gc) * L**2 / 2 * (y + z) / (E * I) * np.sign(-gc)
                got = el.end_strain_from_reaction(X, [e], [end], R[None], [y], [z])[0, 0, 0]
                point = el.strain_at(X, [e], [float(end)], [y], [z])[0, 0, 0]
                assert got == pytest.approx(exact, rel=1e-8)
                assert point == pytest.approx(exact * (1 - 1 / (6 * n**2)), rel=1e-6)


def test_half_turn_frame_free_regular_framed_non_finite():
    """Reference: a rigid half turn (the README's 180-degree fold, tangent exactly reversed)
    is strain free.  Frame-free elements (square section) give zero, finite forces and
    Jacobians; framed ones (3:1 rectangle) give non-finite values the stepper rejects, never
    an exception (numba error_model="numpy"); outputs stay finite (half-turn frame)."""
    for sec in (SQUARE, RECT):
        el = element(straight(3), section=sec)
        q = rotate(el.ref_nodes.reshape(-1), rotation((0, 0, 1), np.pi))
        with np.errstate(all="ignore"):
            f, K, _ = el.global_jacobians(q)
            fn = element(straight(3), section=sec, kernels="numpy").global_forces(q)
        X = el.element_vectors(q)
        eps = el.strain_at(X, [0, 2], [0.0, 1.0], [sec.extent_y, 0.0], [0.0, sec.extent_z])
        F = el.section_frames_at(X, [1], [0.5])[0]
        assert np.abs(eps).max() < 1e-12
        assert np.allclose(F.T @ F, np.eye(3)) and np.allclose(F[:, 0], [-1, 0, 0])
        if sec is SQUARE:
            assert np.isfinite(K).all() and np.abs(f).max() < 1e-9 and np.abs(fn).max() < 1e-9
        else:
            assert not np.isfinite(f).all() and not np.isfinite(fn).all()
