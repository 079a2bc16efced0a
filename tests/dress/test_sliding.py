"""Sliding guides and retraction springs.

References: the configurational ("Eshelby-like") force of a rod leaving a frictionless
sleeve, F = M^2 / (2 E I) with M the bending moment at the exit (Bigoni, Dal Corso, Bosi &
Misseroni 2015, Proc. R. Soc. A 471: 20140232), with the exit moment from the large-deflection
cantilever under a tip load (elastica, solved here by shooting); statics of a hanging cable
on a spring; central finite differences for the Jacobians.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cable_sim.runs.build import build
from cable_sim.runs.mounting import mounting_report, slid_lengths
from cable_sim.runs.simulate import installed_state
from tests.dress.helpers import EI, routed


def cantilever_reach(length, P):
    """Horizontal reach of a cantilever of ``length`` under a vertical dead tip load P."""
    # theta' = m / EI with m(s) = P (x_tip - x(s)): shoot on the tip abscissa
    def run(xt):
        def rhs(s, y):
            return [math.cos(y[2]), math.sin(y[2]), -P * (xt - y[0]) / EI]
        return solve_ivp(rhs, (0, length), [0, 0, 0], rtol=1e-12, atol=1e-14).y[0, -1] - xt
    return brentq(run, 0.5 * length, length)


def propped_cantilever(a, q, b):
    """Clamped at 0, on a roller at a, an overhang b beyond it, uniform load q (small
    deflection): the roller's reaction and the arc length from the clamp to the roller."""
    M = q * b * b / 2                              # the overhang's moment at the roller
    # w = c2 x^2 + c3 x^3 - q x^4 / (24 EI), w(a) = 0, EI w''(a) = -M
    A = np.array([[a ** 2, a ** 3], [2.0, 6 * a]])
    c2, c3 = np.linalg.solve(A, [q * a ** 4 / (24 * EI), -M / EI + q * a ** 2 / (2 * EI)])
    x = np.linspace(0.0, a, 20001)
    wp = 2 * c2 * x + 3 * c3 * x ** 2 - q * x ** 3 / (6 * EI)
    shear_left = EI * (6 * c3 - q * a / EI)        # EI w'(3) at the roller, span side
    R = -shear_left + q * b
    return R, np.trapezoid(0.5 * wp ** 2, x)


@pytest.mark.parametrize("element", ["ancf_cable", "ancf3333"])
def test_ring_on_a_cantilever_matches_the_propped_cantilever(element):
    """Reference: the propped cantilever (clamp and roller, Euler-Bernoulli): a 0.5 m cable
    clamped at the origin along +x, through a ring at x = 0.4 m, sagging under its weight:
    the ring's vertical reaction and the length the cable slid into the span (the integral
    of w'^2 / 2 over it) within 1 % (ancf3333's slid length: 2 %)."""
    a, L, rho = 0.4, 0.5, 100.0
    q = rho * math.pi * 0.01 ** 2 / 4 * 9.81
    sc = routed([{"name": "a", "s": 0.0},
                 {"name": "ring", "s": a, "mode": "ring", "position": [a, 0.0, 0.0]}],
                length=L, elements=20, element=element, gravity=(0.0, 0.0, -9.81),
                density=rho)
    sim = build(sc)
    st = installed_state(sc, sim)
    R, slid = propped_cantilever(a, q, L - a)
    rep = mounting_report(sim, st.q, st.lam)["holds"]["ring"]
    assert rep["force_local_N"][2] == pytest.approx(R, rel=0.01)
    # ancf3333 slides 1.5 % more at 20 and 40 elements alike (its shear-deformable,
    # continuum section: a property of the element, not the mesh)
    tol = 0.01 if element == "ancf_cable" else 0.02
    assert slid_lengths(sim, st.q)["ring"] == pytest.approx(slid, rel=tol)


@pytest.mark.parametrize("element", ["ancf_cable", "ancf3333"])
def test_sleeve_slides_towards_the_eshelby_balance(element):
    """Reference: Bigoni et al. (2015). A 0.6 m cable through a sleeve at the origin (axis
    +x), its inner end pulled back by a constant-force spring F, its outer end loaded by P
    downwards, slides until F = M^2 / (2 E I) with M = P x_tip.  A point sleeve puts a
    curvature jump (0 inside, M / EI outside) inside an element, which the element smears:
    its configurational force comes out 12 % low at 24 and 48 elements, so the slid length
    is 6.5 % (5.9 %) short.  Measured here: within 7 %, the vertical reaction P and axial
    reaction F exact, the moment P x_tip within 1 %."""
    L, P, F = 0.6, 0.02, 0.004
    outer = brentq(lambda l: (P * cantilever_reach(l, P)) ** 2 / (2 * EI) - F, 0.05, L)
    sc = routed([{"name": "sleeve", "s": 0.3, "mode": "sliding"}], length=L, elements=24,
                element=element, load={"tip_force": [0.0, 0.0, -P]},
                springs=[{"name": "back", "s": 0.0, "law": "constant", "preload": F,
                          "position": [-100.0, 0.0, 0.0]}],
                # numba: with ancf3333 and the numpy kernels (equal to 5e-16 in the mounting's
                # matrix and residual) the release from the straight start stalls at 8 % of
                # the way: the slide is flat to first order there, and round-off decides
                solver={"kernels": "numba"})
    sim = build(sc)
    st = installed_state(sc, sim)
    s_guide = sim.route.guides[0].position(st.q)
    assert L - s_guide == pytest.approx(outer, rel=0.07)
    rep = mounting_report(sim, st.q, st.lam)["holds"]["sleeve"]
    Fl = np.array(rep["force_local_N"])
    assert Fl[2] == pytest.approx(P, rel=1e-4)
    assert Fl[0] == pytest.approx(F, rel=1e-4)
    assert rep["torque_Nm"] == pytest.approx(P * sim.tip(st.q)[0], rel=0.01)


def test_spring_holds_a_hanging_cable_at_the_spring_law_length():
    """Reference: statics. A 1 m cable hangs through a sleeve (axis -z) at the origin; its
    upper end hangs on a linear spring (k = 20 N/m, preload 0 at 0.3 m) from a point 0.8 m
    above.  The spring carries the cable's whole weight w L (the straight cable leaves the
    sleeve with no moment, so no configurational force): length 0.3 + w L / k within 1 %,
    and the hanging length below the sleeve 1 - (0.8 - length) - axial stretch."""
    rho, d, k = 1000.0, 0.01, 20.0
    w = rho * math.pi * d ** 2 / 4 * 9.81
    sc = routed([{"name": "ring", "s": 0.4, "mode": "sliding", "tangent": [0.0, 0.0, -1.0]}],
                length=1.0, elements=20, gravity=(0.0, 0.0, -9.81), density=rho,
                springs=[{"name": "retractor", "s": 0.0, "stiffness": k, "free_length": 0.3,
                          "position": [0.0, 0.0, 0.8]}])
    sim = build(sc)
    st = installed_state(sc, sim)
    length, T, _ = sim.route.springs[0].state(st.q, None, 0.0)
    assert T == pytest.approx(w * 1.0, rel=0.01)
    assert length == pytest.approx(0.3 + w / k, rel=0.01)
    s_ring = sim.route.guides[0].position(st.q)
    assert s_ring == pytest.approx(0.8 - length, rel=0.01)


def _fd_check(con, q, t, lam, v):
    """Jacobian, Hessian term and gamma of a constraint against central differences."""
    h = 1e-6
    J = con.jac(q, t)
    cols = con.cols.copy()
    Jfd = np.zeros_like(J)
    for j, c in enumerate(cols):
        dq = np.zeros_like(q)
        dq[c] = h
        Jfd[:, j] = (con.phi(q + dq, t) - con.phi(q - dq, t)) / (2 * h)
    assert np.allclose(J, Jfd, atol=1e-6 * np.abs(J).max())
    H = con.hess(q, t, lam)
    Hfd = np.zeros_like(H)
    for j, c in enumerate(cols):
        dq = np.zeros_like(q)
        dq[c] = h
        Hfd[:, j] = (con.jac(q + dq, t).T @ lam - con.jac(q - dq, t).T @ lam) / (2 * h)
    assert np.allclose(H, Hfd, atol=1e-5 * max(np.abs(H).max(), 1e-12))
    # gamma = -d/dt(phi_q) v along the motion q + v t (a fixed guide: no explicit t)
    g = con.gamma(q, v, t)
    e = 1e-5
    second = (con.phi(q + e * v, t) - 2 * con.phi(q, t) + con.phi(q - e * v, t)) / e ** 2
    assert np.allclose(-g, second, atol=1e-4 * max(np.abs(g).max(), 1e-9))


@pytest.mark.parametrize("element", ["ancf_cable", "ancf3333"])
def test_sliding_guide_jacobians_match_finite_differences(element):
    """Reference: central differences of phi, phi_q^T lam and phi along a motion."""
    sc = routed([{"name": "g", "s": 0.31, "mode": "sliding", "tangent": [1.0, 0.2, 0.1]}],
                length=1.0, elements=5, element=element)
    sim = build(sc)
    rng = np.random.default_rng(3)
    q = sim.model.q0 + 0.02 * rng.standard_normal(sim.model.n)
    q[sim.route.guides[0].s_index] = 0.37
    v = rng.standard_normal(sim.model.n)
    g = sim.route.guides[0]
    _fd_check(g, q, 0.0, rng.standard_normal(g.m), v)


def test_spring_jacobians_match_finite_differences():
    """Reference: central differences of Q in q and v (stops and damping active)."""
    sc = routed([{"name": "a", "s": 0.0}], length=1.0, elements=4,
                springs=[{"name": "sp", "s": 0.7, "stiffness": 50.0, "free_length": 0.4,
                          "max_length": 0.5, "damping": 3.0, "position": [0.2, 0.3, 0.4]}])
    sim = build(sc)
    sp = sim.route.springs[0]
    rng = np.random.default_rng(1)
    q = sim.model.q0 + 0.05 * rng.standard_normal(sim.model.n)
    v = rng.standard_normal(sim.model.n)
    Q, rows, cols, K, C = sp.jacobians(q, v, 0.0)
    Kd = np.zeros((len(q), len(q)))
    Cd = np.zeros_like(Kd)
    np.add.at(Kd, (rows, cols), K)
    np.add.at(Cd, (rows, cols), C)
    h = 1e-7
    for c in sp.cols:
        dq = np.zeros_like(q)
        dq[c] = h
        dK = -(sp.forces(q + dq, v, 0.0) - sp.forces(q - dq, v, 0.0)) / (2 * h)
        # linear in v: a large step is exact and free of round-off
        dC = -(sp.forces(q, v + 1e4 * dq, 0.0) - sp.forces(q, v - 1e4 * dq, 0.0)) / (2e4 * h)
        assert np.allclose(Kd[:, c], dK, atol=1e-6 * np.abs(K).max())
        assert np.allclose(Cd[:, c], dC, atol=1e-6 * np.abs(C).max())
