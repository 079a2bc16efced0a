"""Static and modal verification of ANCF 3333 cantilevers (clamp: r, r_y, r_z of node 0).

Small-deflection references are Timoshenko beam theory with shear coefficient 1 (the
element's continuum limit: linear section fields carry a uniform shear strain) on top of
the Euler-Bernoulli terms the contract names; the clamp top-fibre strain
``eps = M(0) h / (2 E I)`` is exact in both theories.  Run with ``-s`` to see the tables.
"""

import numpy as np
import pytest

from cable_sim.mechanics.section import Section

from tests.mechanics.element_helpers import (
    E, L, MATTIASSON, RHO, beam, elastica_tip, frequencies, gravity,
                      linear_static, load_vector, material, newton_static, order, square,
                      tip_torque)

CLAMP = np.arange(9)              # r, r_y, r_z of the first node
MESHES = (2, 4, 8, 16)


def cantilever_errors(kind, slender, integration, nu=0.3, meshes=MESHES):
    """Relative errors of the tip deflection and of the clamp top-fibre axial strain
    (z = +h/2, xi = 0) for a tip load or gravity, linear theory (the tangent at the
    reference, exact for the discretisation's small-deflection response), square section."""
    h = L / slender
    sec, mat = square(h=h, w=h), material(nu)
    I, A, G = sec.Iy, sec.area, mat.shear_modulus
    rows = []
    for ne in meshes:
        el = beam(ne, section=sec, mat=mat, integration=integration)
        if kind == "tip":
            P = 1.0
            loads = load_vector(el, 2 * ne, [0.0, 0.0, -P])
            w_ref = P * L**3 / (3 * E * I) + P * L / (G * A)
            M0 = P * L
        else:
            g = 9.81
            q = RHO * A * g
            loads = gravity(el, [0.0, 0.0, -g])
            w_ref = q * L**4 / (8 * E * I) + q * L**2 / (2 * G * A)
            M0 = q * L**2 / 2
        qs = linear_static(el, loads, CLAMP)
        w = -(qs[9 * 2 * ne + 2] - el.ref_nodes[-1, 0, 2])
        eps = linearised_strain(el, qs, [0], [0.0], [0.0], [h / 2])[0, 0, 0]
        rows.append((w / w_ref - 1.0, eps / (M0 * h / (2 * E * I)) - 1.0))
    return np.array(rows)


def linearised_strain(el, q, *points):
    """Linear-theory strain of the displacement u = q - q_ref: Green-Lagrange strain is
    quadratic in u, so (eps(q_ref + u) - eps(q_ref - u)) / 2 is its linear part exactly."""
    q0 = el.ref_nodes.reshape(-1)
    u = q - q0
    op = el.strain_operator(*points)
    return 0.5 * (op(el.element_vectors(q0 + u)) - op(el.element_vectors(q0 - u)))


def print_table(title, errors, meshes=MESHES):
    print(f"\n{title}")
    print("  n_el   tip error   order   clamp-strain error   order")
    o_w, o_e = order(errors[:, 0]), order(errors[:, 1])
    # no order between errors at round-off level (exact discretisation)
    exact = np.abs(errors) < 1e-7
    for i, ne in enumerate(meshes):
        ow = ("  n/a " if exact[i - 1:i + 1, 0].all() else f"{o_w[i - 1]:6.2f}") if i else "     -"
        oe = ("  n/a " if exact[i - 1:i + 1, 1].all() else f"{o_e[i - 1]:6.2f}") if i else "     -"
        print(f"  {ne:4d}  {errors[i, 0]:+.3e}  {ow}     {errors[i, 1]:+.3e}     {oe}")


@pytest.mark.parametrize("slender", [15, 300])
def test_tip_load_convergence(slender):
    """Reference: P L^3/(3 E I) + P L/(G A) and eps(0, h/2) = P L h/(2 E I).

    Default ("reduced") integration: nodally exact deflection and exact clamp strain (the
    bending moment is linear, which the element's linear curvature represents) on any mesh.
    Exactly integrated ("poisson_split", Chrono's scheme): transverse shear locking, mild at
    L/h = 15, at L/h = 300 the element degenerates to piecewise constant curvature: tip error
    -1/(4 n^2) (order 2), clamp strain -1/(2 n) (order 1)."""
    red = cantilever_errors("tip", slender, "reduced")
    split = cantilever_errors("tip", slender, "poisson_split")
    print_table(f"tip load, L/h = {slender}, nu = 0.3, integration = reduced", red)
    print_table(f"tip load, L/h = {slender}, nu = 0.3, integration = poisson_split", split)
    # round-off only: cond(K) grows like (l/h)^2, so 1e-9 at L/h = 15, 1e-7 at 300
    assert np.max(np.abs(red)) < (1e-9 if slender == 15 else 1e-7)
    if slender == 300:
        np.testing.assert_allclose(split[:, 0], -0.25 / np.array(MESHES) ** 2, rtol=0.05)
        np.testing.assert_allclose(split[:, 1], -0.5 / np.array(MESHES), rtol=0.05)
        assert np.all(np.abs(order(split[:, 1]) - 1.0) < 0.05)
    else:
        assert np.all(order(split[:, 0]) > 2.0) and np.all(order(split[:, 1]) > 1.4)


@pytest.mark.parametrize("slender", [15, 300])
def test_gravity_convergence(slender):
    """Reference: q L^4/(8 E I) + q L^2/(2 G A) and eps(0, h/2) = q L^2 h/(4 E I).

    Default integration: nodally exact deflection, clamp strain O(h^2), -1/(6 n^2): the
    element's curvature is linear, the moment quadratic."""
    red = cantilever_errors("gravity", slender, "reduced")
    split = cantilever_errors("gravity", slender, "poisson_split")
    print_table(f"gravity, L/h = {slender}, nu = 0.3, integration = reduced", red)
    print_table(f"gravity, L/h = {slender}, nu = 0.3, integration = poisson_split", split)
    assert np.max(np.abs(red[:, 0])) < (1e-9 if slender == 15 else 1e-7)
    np.testing.assert_allclose(red[:, 1], -1.0 / (6.0 * np.array(MESHES) ** 2), rtol=2e-3)
    assert np.all(np.abs(order(red[:, 1]) - 2.0) < 0.01)
    assert abs(red[-1, 1]) < 1e-3
    if slender == 300:
        assert np.all(np.abs(order(split[:, 1]) - 1.0) < 0.15)   # shear locking


def test_newton_agrees_with_linear_theory_at_small_load():
    """Reference: the linear solution; the full Newton solver at P L^2/EI = 1e-5 must agree
    to O(P L^2/EI) (geometric nonlinearity), checking the nonlinear path the other tests
    linearise."""
    ne, h = 4, L / 15
    sec = square(h=h, w=h)
    el = beam(ne, section=sec, mat=material(0.3))
    P = 1e-5 * E * sec.Iy / L**2
    loads = load_vector(el, 2 * ne, [0.0, 0.0, -P])
    ql, qn = linear_static(el, loads, CLAMP), newton_static(el, loads, CLAMP)
    tip = 9 * 2 * ne + 2
    assert abs(qn[tip] / ql[tip] - 1.0) < 1e-5
    assert np.max(np.abs(el.global_forces(qn) - loads)[9:]) < 1e-5 * P


def test_poisson_locking_and_its_remedy():
    """Reference: with nu = 0.3 and the whole D integrated over the section ("full"), the
    bending stiffness is E* I with E* = E (1 - nu)/((1 + nu)(1 - 2 nu)) = 1.346 E (linear
    section fields cannot contract); the D0/Dv split removes it (tip error < 1e-8 with the
    default, < 1e-4 with poisson_split at 16 elements)."""
    slender, nu = 15, 0.3
    full = cantilever_errors("tip", slender, "full", nu=nu, meshes=(16,))
    split = cantilever_errors("tip", slender, "poisson_split", nu=nu, meshes=(16,))
    red = cantilever_errors("tip", slender, "reduced", nu=nu, meshes=(16,))
    h = L / slender
    I, A, G = h**4 / 12, h * h, E / (2 * (1 + nu))
    Estar = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    predicted = (L**3 / (3 * Estar * I) + L / (G * A)) / (L**3 / (3 * E * I) + L / (G * A)) - 1
    print(f"\nPoisson locking, nu = 0.3, L/h = 15, 16 elements: tip error full {full[0, 0]:+.4f} "
          f"(E* prediction {predicted:+.4f}), poisson_split {split[0, 0]:+.2e}, "
          f"reduced {red[0, 0]:+.2e}; clamp strain full {full[0, 1]:+.4f}")
    assert abs(full[0, 0] - predicted) < 3e-3
    assert abs(split[0, 0]) < 1e-4 and abs(red[0, 0]) < 1e-8


@pytest.mark.parametrize("integration", ["reduced"])
def test_mattiasson_large_deflection(integration):
    """Reference: Mattiasson (1981) tip displacements for P L^2/EI = 1, 2, 5, 10 (also
    recomputed here from the elastica, 2e-5); L/h = 100, nu = 0.3, 16 elements; the
    remaining 1e-4 is mostly the shear and axial compliance the elastica ignores.

    Clamp top-fibre strain: statics gives the clamp moment M0 = P x_tip exactly, so the
    reference is M0 h/(2 E I) up to the finite-strain terms of O(eps) (< 3e-3 here).  The
    assumed strain (strain_at's default) meets it; the pointwise strain of the position
    field carries the parasitic membrane strain the reduced energy does not see (+6 % to
    +26 % here), which is why it is not the default output."""
    ne, h = 16, L / 100
    sec = square(h=h, w=h)
    el = beam(ne, section=sec, mat=material(0.3), integration=integration)
    q, prev = None, None
    print(f"\nMattiasson, L/h = 100, nu = 0.3, {ne} elements, integration = {integration}")
    print("  PL^2/EI   u/L        err        w/L        err       clamp strain: assumed "
          "pointwise")
    for k, (u_lit, w_lit) in MATTIASSON.items():
        u_el, w_el = elastica_tip(k)
        assert abs(u_el - u_lit) < 2e-5 and abs(w_el - w_lit) < 2e-5
        P = k * E * sec.Iy / L**2
        loads = load_vector(el, 2 * ne, [0.0, 0.0, -P])
        q = newton_static(el, loads, CLAMP, q0=q, steps=3, start=prev)
        prev = loads
        u = (L - q[9 * 2 * ne]) / L
        w = -q[9 * 2 * ne + 2] / L
        X = el.element_vectors(q)
        eps_ref = P * q[9 * 2 * ne] * h / (2 * E * sec.Iy)
        e_as = el.strain_at(X, [0], [0.0], [0.0], [h / 2])[0, 0, 0] / eps_ref - 1
        e_pw = el.strain_at(X, [0], [0.0], [0.0], [h / 2], assumed=False)[0, 0, 0] / eps_ref - 1
        print(f"  {k:5.1f}   {u:.5f}  {u / u_lit - 1:+.2e}   {w:.5f}  {w / w_lit - 1:+.2e}"
              f"        {e_as:+.2e}  {e_pw:+.2e}")
        assert abs(u / u_lit - 1) < 3e-4 and abs(w / w_lit - 1) < 3e-4
        assert abs(e_as) < 3e-3 and e_pw > 0.05


def test_first_bending_frequency():
    """Reference: (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)) (Euler-Bernoulli), L/h = 100;
    8 and 16 elements within 2e-4 (shear and rotary inertia lower it by ~7e-5)."""
    h = L / 100
    sec = square(h=h, w=h)
    f_ref = 1.8751**2 / (2 * np.pi) * np.sqrt(E * sec.Iy / (RHO * sec.area * L**4))
    for ne in (8, 16):
        f = frequencies(beam(ne, section=sec, mat=material(0.3)), CLAMP, count=2)
        print(f"\nfirst bending frequency, {ne} elements: {f[0]:.6f} Hz, "
              f"error {f[0] / f_ref - 1:+.2e}")
        assert abs(f[0] / f_ref - 1) < 2e-4
        assert abs(f[1] / f[0] - 1) < 1e-9          # square section: y and z modes coincide


@pytest.mark.parametrize("section", [Section("circle", diameter=0.01),
                                     Section("annulus", diameter=0.01, inner_diameter=0.006),
                                     Section("rectangle", width=0.02, height=0.01)],
                         ids=lambda s: s.shape)
def test_twisted_cantilever(section):
    """Reference: end torque T twists the tip by T L / (G J).  Exact for the circle and the
    annulus (no warping).  A rectangle's linear section field cannot warp, so the element's
    torsion stiffness is G Ip (Ip = Iy + Iz), not the Saint-Venant G J: the tip rotation is
    T L/(G Ip) (J/Ip = 0.549 for 2:1), checked to 1%: r_y and r_z carry different torsion
    stiffnesses (G Iz, G Iy) and the in-plane section shear couples them, which leaves
    boundary layers at the clamp and the loaded end (+0.48% converged; none for a square)."""
    mat = material(0.3)
    G = mat.shear_modulus
    for ne in (2, 8):
        el = beam(ne, section=section, mat=mat)
        T = 1.0
        q = linear_static(el, tip_torque(el, 2 * ne, T), CLAMP)
        tip = 9 * 2 * ne
        ry, rz = q[tip + 3: tip + 6], q[tip + 6: tip + 9]
        phi = 0.5 * (ry[2] - rz[1])                 # mean small rotation of r_y and r_z
        ref = T * L / (G * section.J)
        print(f"\ntorsion {section.shape}, {ne} elements: phi G J/(T L) = {phi / ref:.6f}, "
              f"phi G Ip/(T L) = {phi * G * section.Ip / (T * L):.6f}")
        if section.shape == "rectangle":
            assert abs(phi * G * section.Ip / (T * L) - 1) < 1e-2
        else:
            assert abs(phi / ref - 1) < 1e-10


@pytest.mark.parametrize("section", [Section("circle", diameter=0.006),
                                     Section("annulus", diameter=0.006, inner_diameter=0.004)],
                         ids=lambda s: s.shape)
def test_round_section_cantilever(section):
    """Reference: tip load P L^3 / (3 E pi (d^4 - di^4)/64) (+ P L/(G A)), L/d = 50:
    the section quadrature integrates the disk and the annulus exactly, so the default
    element reproduces Timoshenko's value to round-off and Euler-Bernoulli's to the shear
    term (5e-4); gravity likewise."""
    mat = material(0.3)
    I = np.pi * (section.diameter**4 - section.inner_diameter**4) / 64
    G, A = mat.shear_modulus, section.area
    for ne in (2, 8):
        el = beam(ne, section=section, mat=mat)
        q = linear_static(el, load_vector(el, 2 * ne, [0.0, 0.0, -1.0]), CLAMP)
        w = -q[9 * 2 * ne + 2]
        assert abs(w / (L**3 / (3 * E * I) + L / (G * A)) - 1) < 1e-8
        assert abs(w / (L**3 / (3 * E * I)) - 1) < 5e-4
        q = linear_static(el, gravity(el, [0.0, -9.81, 0.0]), CLAMP)   # bends about z
        qd = RHO * A * 9.81
        w = -q[9 * 2 * ne + 1]
        assert abs(w / (qd * L**4 / (8 * E * I) + qd * L**2 / (2 * G * A)) - 1) < 1e-8


def test_locking_of_the_schemes_in_large_deflection():
    """Reference: Mattiasson (1981), P L^2/EI = 1 and 10, L/h = 100, nu = 0.3, 8 and 16
    elements, every scheme (the table of NOTES.md).  Exactly integrated schemes lock in
    transverse shear and membrane; "reduced_shear" removes the first only; "reduced" both
    (and is 5 to 70 times closer at 16 elements)."""
    h = L / 100
    sec = square(h=h, w=h)
    worst = {}
    print("\nMattiasson, L/h = 100, nu = 0.3: relative error of w_tip / u_tip")
    print("  scheme          n_el   k = 1                 k = 10")
    for integration in ("reduced", "reduced_shear", "poisson_split", "chrono"):
        for ne in (8, 16):
            el = beam(ne, section=sec, mat=material(0.3), integration=integration)
            q, prev, cells, errs = None, None, [], []
            for k in (1.0, 10.0):
                loads = load_vector(el, 2 * ne, [0.0, 0.0, -k * E * sec.Iy / L**2])
                q = newton_static(el, loads, CLAMP, q0=q, steps=4 if k > 1 else 2,
                                  start=prev)
                prev = loads
                u_lit, w_lit = MATTIASSON[k]
                ew = -q[9 * 2 * ne + 2] / L / w_lit - 1
                eu = (L - q[9 * 2 * ne]) / L / u_lit - 1
                cells.append(f"{ew:+.2e} / {eu:+.2e}")
                errs += [abs(ew), abs(eu)]
            worst[integration, ne] = max(errs)
            print(f"  {integration:14s}  {ne:4d}   {cells[0]}   {cells[1]}")
    for ne in (8, 16):
        assert worst["reduced", ne] * 5 < min(worst[s, ne] for s in
                                              ("reduced_shear", "poisson_split", "chrono"))


def test_curved_reference_cantilever():
    """Reference: a quarter-circle cantilever (radius R, clamped tangent to x, in-plane tip
    load P along the clamp normal): Castigliano, delta = P R^3/(E I) (3 pi/4 - 2) +
    P R pi/4 (1/(E A) + 1/(G A)); R/h = 100.  The default converges (1e-4 at 16 elements);
    the exactly integrated scheme shows the membrane locking of curved elements (-50 % at
    8 elements)."""
    R, nu = 0.2, 0.3
    h = R / 100
    sec, mat = square(h=h, w=h), material(nu)
    arc = np.pi / 2 * R
    ref = (R**3 / (E * sec.Iy) * (3 * np.pi / 4 - 2)
           + R * np.pi / 4 * (1 / (E * sec.area) + 1 / (mat.shear_modulus * sec.area)))
    from tests.mechanics.element_helpers import ANCF3333, arc_nodes, chain_connectivity
    errs = {}
    for integration in ("reduced", "poisson_split"):
        for ne in (4, 8, 16):
            el = ANCF3333(arc_nodes(arc, ne, 1 / R), chain_connectivity(ne),
                          np.full(ne, arc / ne), sec, mat, integration=integration)
            q = linear_static(el, load_vector(el, 2 * ne, [0.0, 0.0, 1.0]), CLAMP)
            errs[integration, ne] = (q[9 * 2 * ne + 2] - el.ref_nodes[-1, 0, 2]) / ref - 1
    print("\nquarter-circle cantilever, R/h = 100, tip deflection error:")
    for ne in (4, 8, 16):
        print(f"  {ne:3d} elements: reduced {errs['reduced', ne]:+.2e}, "
              f"poisson_split {errs['poisson_split', ne]:+.2e}")
    assert abs(errs["reduced", 8]) < 5e-3 and abs(errs["reduced", 16]) < 2e-4
    assert errs["poisson_split", 8] < -0.3
