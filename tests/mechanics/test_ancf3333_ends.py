"""ANCF 3333 at a held chain end: the strain from the support's reaction, the beam stress."""

import numpy as np
import pytest

from cable_sim.mechanics.section import Section
from cable_sim.mechanics.strain import beam_stress, stress_from_strain

from tests.mechanics.element_helpers import (
    E, L, RHO, beam, gravity, load_vector, material, newton_static)

RECT = Section("rectangle", width=0.03, height=0.01)        # 3:1: two bending stiffnesses
G_DIR = np.array([0.0, -0.6, -0.8])                         # gravity with a lateral part
P_TIP = np.array([0.3, 0.4, -1.0])                          # tip load: axial and lateral


def cantilever(ne, end, load, nu=0.3):
    """A cantilever held (r, r_y, r_z) at its first (end 0) or last node (end 1), small
    loads (linear regime); returns the element, q and the support's reaction on the node."""
    el = beam(ne, section=RECT, mat=material(nu))
    held = 0 if end == 0 else 2 * ne
    free = 2 * ne - held
    if load == "gravity":
        f = gravity(el, 9.81e-3 * G_DIR)
    else:
        f = load_vector(el, free, 1e-3 * P_TIP)
    fixed = np.arange(9 * held, 9 * held + 9)
    q = newton_static(el, f, fixed)
    # what the support applies, as the stepper's constraint force: f_int - f on its dofs
    return el, q, (el.global_forces(q) - f)[fixed]


def euler_bernoulli(load, end, y, z):
    """Reference: the held end's fibre strain of an Euler-Bernoulli cantilever, linear
    theory: axial N / EA and moments about the width and height axes by statics (gravity
    q L^2 / 2, tip force P L; the loads' lateral part bends about the height axis; the tip
    force's axial part pulls the first node's support, pushes the last node's)."""
    A = RECT.area
    if load == "gravity":
        w = RHO * A * 9.81e-3 * G_DIR           # load per length, world (x along the cable)
        N, V = 0.0, w * L**2 / 2                # moment arm L / 2 of the total w L
    else:
        P = 1e-3 * P_TIP
        N, V = P[0] * (1 if end == 0 else -1), P * L
    # a transverse load along +z bends the held end's top fibre (+z) in tension by V_z / I
    return N / (E * A) - V[2] * z / (E * RECT.Iy) - V[1] * y / (E * RECT.Iz)


FIBRES = [(0.0, 0.005), (0.015, 0.0), (-0.015, 0.0), (0.0, -0.005)]


@pytest.mark.parametrize("end", [0, 1])
@pytest.mark.parametrize("load", ["gravity", "tip"])
def test_end_strain_from_reaction_matches_euler_bernoulli_on_any_mesh(end, load):
    """Reference: Euler-Bernoulli statics of the held end (``euler_bernoulli``), top, side
    and bottom fibres, 1 to 4 elements; the element's own end strain (extrapolated from its
    Gauss points) is off by O(h^2) under gravity (its curvature is linear in an element, the
    moment quadratic), the reaction's within 1e-5 on every mesh (the shear deformation and
    the linear regime's 1e-6 deflection are the residue)."""
    y, z = (np.array(c) for c in zip(*FIBRES))
    point_err = []
    for ne in (1, 2, 4):
        el, q, R = cantilever(ne, end, load)
        X = el.element_vectors(q)
        e = 0 if end == 0 else ne - 1
        op = el.end_strain_operator(np.full(4, e), np.full(4, end), y, z)
        got = op(X, np.tile(R, (4, 1)))[:, 0, 0]
        point = el.strain_at(X, np.full(4, e), np.full(4, float(end)), y, z)[:, 0, 0]
        exact = euler_bernoulli(load, end, y, z)
        scale = np.abs(exact).max()
        assert np.abs(got - exact).max() < 1e-5 * scale
        point_err.append(np.abs(point - exact).max() / scale)
    if load == "gravity":
        assert point_err[0] > 0.02 and point_err[2] < point_err[0] / 8   # O(h^2), not exact


def test_end_strain_removes_the_kelvin_voigt_part():
    """Reference: a support's reaction carries the damping stress tau E d(eps)/dt: with the
    deflection growing at 10 / s (tau = 0.02 s: the reaction 20 % above the elastic one),
    the element's strain rate at the fibre gives the elastic strain back, to the rate's own
    end error (2 elements under gravity: 4 % of the 20 %)."""
    el = beam(2, section=RECT, mat=material(0.3), damping=0.02)
    f = gravity(el, 9.81e-3 * G_DIR)
    fixed = np.arange(9)
    q = newton_static(el, f, fixed)
    v = 10.0 * (q - el.ref_nodes.reshape(-1))       # the deflection growing at 10 / s
    R = (el.global_forces(q, v) - f)[fixed]
    R0 = (el.global_forces(q) - f)[fixed]
    y, z = (np.array(c) for c in zip(*FIBRES))
    op = el.end_strain_operator(np.zeros(4, int), np.zeros(4, int), y, z)
    X, V = el.element_vectors(q), el.element_vectors(v)
    damped = op(X, np.tile(R, (4, 1)), V)[:, 0, 0]
    elastic = op(X, np.tile(R0, (4, 1)))[:, 0, 0]
    assert np.abs(damped - elastic).max() < 0.01 * np.abs(elastic).max()
    # without V the damping part stays in: tau omega = 20 %
    assert np.abs(op(X, np.tile(R, (4, 1)))[:, 0, 0] / elastic - 1.2).max() < 0.01


def test_beam_stress_is_E_eps_where_lame_is_poisson_locked():
    """Reference: Euler-Bernoulli, the clamp's top-fibre stress M c / I of a tip-loaded
    cantilever at nu = 0.3 (4 elements): the beam stress state gives it; Lame's tensor of the
    same strain gives (1 - nu) / ((1 + nu)(1 - 2 nu)) = 1.346 times it (the section cannot
    contract by -nu kappa z with linear section fields); shears are 2 G eps_1j."""
    nu = 0.3
    el, q, _ = cantilever(4, 0, "tip", nu)
    eps = el.strain_at(el.element_vectors(q), [0], [0.0], [0.0], [0.005])
    exact = -1e-3 * P_TIP[2] * L * 0.005 / RECT.Iy + 1e-3 * P_TIP[0] / RECT.area
    S = beam_stress(eps, el.material)[0]
    assert S[0, 0] == pytest.approx(exact, rel=2e-3)
    lame = stress_from_strain(eps, el.material)[0, 0, 0]
    assert lame / S[0, 0] == pytest.approx((1 - nu) / ((1 + nu) * (1 - 2 * nu)), rel=0.02)
    assert np.all(S[1:, 1:] == 0) and S[0, 1] == pytest.approx(
        2 * el.material.shear_modulus * eps[0, 0, 1])
