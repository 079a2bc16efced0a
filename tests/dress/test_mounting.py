"""Mounting a straight cable onto its route: the installed state against the elastica.

References: the planar elastica (Euler 1744) solved here by shooting to 1e-10 (its bending
moment is affine in position for an end-loaded rod, EI theta' = c0 + c1 x + c2 z); pure
bending of a rod into a circular arc, M = E I / R; uniform torsion of a round rod,
T = G J phi / L.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from cable_sim.runs.build import build
from cable_sim.runs.mounting import mounting_report
from cable_sim.runs.simulate import installed_state
from tests.dress.helpers import EI, GJ, routed


def _mounted(scene):
    sim = build(scene)
    st = installed_state(scene, sim)
    return sim, st, mounting_report(sim, st.q, st.lam)


def elastica(length, end, theta_end):
    """End moments and force of a planar elastica clamped at the origin along +x and at
    ``end`` (x, z) with its tangent turned by ``theta_end`` (towards +z)."""
    def shoot(c):
        def rhs(s, y):
            x, z, th = y
            return [math.cos(th), math.sin(th), (c[0] + c[1] * x + c[2] * z) / EI]
        y = solve_ivp(rhs, (0, length), [0, 0, 0], rtol=1e-12, atol=1e-14).y[:, -1]
        return [y[0] - end[0], y[1] - end[1], y[2] - theta_end], y
    c = fsolve(lambda c: shoot(c)[0], [EI * theta_end / length, 0, 0], xtol=1e-13)
    _, y = shoot(c)
    return abs(c[0]), abs(c[0] + c[1] * y[0] + c[2] * y[1]), math.hypot(c[1], c[2])


@pytest.mark.parametrize("element", ["ancf_cable", "ancf3333"])
def test_end_rotation_matches_the_elastica(element):
    """Reference: the elastica by shooting. A straight 0.5 m cable clamped at both ends,
    the end moved to (0.35, 0, 0.2) m and turned by 60 degrees: end moments and force
    within 1 %."""
    L, th = 0.5, math.radians(60.0)
    end = (0.35, 0.2)
    sc = routed([{"name": "a", "s": 0.0},
                 {"name": "b", "s": L, "position": [end[0], 0.0, end[1]],
                  "tangent": [math.cos(th), 0.0, math.sin(th)]}], element=element)
    _, _, rep = _mounted(sc)
    Ma, Mb, F = elastica(L, end, th)
    assert rep["holds"]["a"]["torque_Nm"] == pytest.approx(Ma, rel=0.01)
    assert rep["holds"]["b"]["torque_Nm"] == pytest.approx(Mb, rel=0.01)
    assert rep["holds"]["a"]["force_N"] == pytest.approx(F, rel=0.01)
    assert rep["holds"]["b"]["force_N"] == pytest.approx(F, rel=0.01)


@pytest.mark.parametrize("element", ["ancf_cable", "ancf3333"])
def test_quarter_circle_has_moment_EI_over_R_along_it(element):
    """Reference: pure bending, M = E I / R. Clamps at the two ends of a quarter circle of
    radius R = 2 L / pi: end torques, and the bending strain (d/2) / R (so the moment
    E I / R) at every default point along the cable, within 1 %; the end force below 2 % of M / L (none in the reference)."""
    L = 0.5
    R = 2 * L / math.pi
    sc = routed([{"name": "a", "s": 0.0},
                 {"name": "b", "s": L, "position": [R, 0.0, R], "tangent": [0.0, 0.0, 1.0]}],
                element=element)
    sim, st, rep = _mounted(sc)
    for h in ("a", "b"):
        assert rep["holds"][h]["torque_Nm"] == pytest.approx(EI / R, rel=0.01)
        assert rep["holds"][h]["force_N"] < 0.02 * EI / R / L   # ancf3333: 1.3 % of M / L
    from cable_sim.runs.life import scene_points, strain_recovery
    from cable_sim.mechanics.strain import PointEvaluator
    pts = [p for p in scene_points(sc) if p.name.endswith(("_top", "_bottom"))]
    ev = PointEvaluator(sim.cable, pts, strain_recovery(sc), sim.model)
    eps, _, _ = ev.evaluate(st.q, st.lam)
    assert np.max(np.abs(np.abs(eps[:, 0, 0]) / (0.5 * sc.cable.diameter / R) - 1)) < 0.01


def test_twist_between_clamps_is_GJ_phi_over_L():
    """Reference: uniform torsion of a round rod, T = G J phi / L (ancf3333): the end clamp
    turned by 90 degrees about the cable's axis, torque within 1 %."""
    L, phi = 0.5, math.pi / 2
    sc = routed([{"name": "a", "s": 0.0},
                 {"name": "b", "s": L, "position": [L, 0.0, 0.0],
                  "width": [0.0, math.cos(phi), math.sin(phi)]}], element="ancf3333")
    _, _, rep = _mounted(sc)
    assert rep["holds"]["b"]["torque_Nm"] == pytest.approx(GJ * phi / L, rel=0.01)
    assert abs(rep["holds"]["b"]["torque_local_Nm"][0]) == pytest.approx(GJ * phi / L, rel=0.01)
