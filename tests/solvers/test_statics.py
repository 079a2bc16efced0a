"""Static cantilevers against classical beam solutions."""

import numpy as np
import pytest

from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.statics import solve_static

from tests.helpers import E, H, I_BEND, L, RHO, W, cantilever, tip_load

G_ACC = 9.81


def _gravity_tip(n, nu=0.0, integration="poisson_split"):
    cab, md = cantilever(n, gravity=[0, 0, -G_ACC], G_=E / (2 * (1 + nu)),
                         integration=integration)
    return -solve_static(md).q[cab.n - 10]


def test_small_deflection_under_gravity_converges_to_euler_bernoulli():
    """Reference: tip deflection q L^4 / (8 E I) of a cantilever under uniform load (nu = 0)."""
    w_ref = RHO * W * H * G_ACC * L**4 / (8 * E * I_BEND)
    ratios = {n: _gravity_tip(n) / w_ref for n in (1, 2, 4, 8, 16)}
    print("\nelements  w_tip / (qL^4/8EI)")
    for n, r in ratios.items():
        print(f"{n:8d}  {r:.6f}")
    assert ratios[8] == pytest.approx(1.0, rel=0.01)
    errs = [abs(ratios[n] - ratios[16]) for n in (1, 2, 4, 8)]
    assert all(a > b for a, b in zip(errs, errs[1:]))  # monotone mesh convergence


def test_poisson_locking_measured_and_removed_by_split_integration():
    """Reference: q L^4/(8 E I) with nu = 0.3 (Euler-Bernoulli bending has no nu).

    Full integration locks (about 25 % too stiff at any mesh); the Poisson split of the
    elasticity matrix (Chrono's ANCF 3243 remedy) recovers the beam answer.
    """
    w_ref = RHO * W * H * G_ACC * L**4 / (8 * E * I_BEND)
    full = _gravity_tip(8, nu=0.3, integration="full") / w_ref
    split = _gravity_tip(8, nu=0.3, integration="poisson_split") / w_ref
    print(f"\nnu=0.3, 8 elements: full {full:.4f}, poisson_split {split:.4f}")
    assert full < 0.8
    assert split == pytest.approx(1.0, rel=0.01)


@pytest.mark.parametrize("k, u_ref, w_ref", [(1, 0.05643, 0.30172), (2, 0.16064, 0.49346),
                                             (5, 0.38763, 0.71379), (10, 0.55500, 0.81061)])
def test_large_deflection_tip_load_matches_mattiasson(k, u_ref, w_ref):
    """Reference: elliptic-integral solution, Mattiasson (1981), P L^2 / (E I) = k, nu = 0."""
    cab, md = cantilever(16, tip_load(k * E * I_BEND / L**2))
    tip = solve_static(md).q[cab.n - 12: cab.n - 9]
    assert (L - tip[0]) / L == pytest.approx(u_ref, rel=0.01)
    assert -tip[2] / L == pytest.approx(w_ref, rel=0.01)


def test_slender_cable_converges_in_bending():
    """Reference: tip deflection P L^3 / (3 E I) for L/h = 300 (thin-section convergence)."""
    h = L / 300
    I = W * h**3 / 12
    P = 1e-3 * E * I / L**2
    cab, md = cantilever(8, tip_load(P), height=h)
    w = -solve_static(md).q[cab.n - 10]
    assert w / (P * L**3 / (3 * E * I)) == pytest.approx(1.0, rel=0.01)


def test_curved_reference_under_no_load_stays_put():
    """Reference: an initially curved stress-free arc is in equilibrium without load."""
    cab, md = cantilever(4, gravity=[0, 0, 0], curvature=4.0)
    res = solve_static(md)
    assert np.max(np.abs(res.q - cab.q_ref)) < 1e-12


def test_static_failure_is_a_clear_error():
    """A load far beyond any equilibrium of a position-only clamp (free to spin) must fail
    with a message naming the load factor, not return NaN or hang."""
    # Pinned (position-only) cable loaded along its axis in compression: singular tangent.
    def axial(cab):
        f = np.zeros(cab.n)
        f[cab.n - 12] = -1e9
        f[cab.n - 10] = 1e9
        return f
    cab, md = cantilever(2, axial, mode="position")
    with pytest.raises(SolverError, match="load factor"):
        solve_static(md, max_iter=8)


def test_position_and_axis_clamp_of_a_sectioned_element_is_a_scene_error(tmp_path):
    """The position + axial-direction clamp holds r and r_x's direction; with ancf3243 the
    section gradients stay free to shear and twist at the support: a mechanism with no
    static equilibrium (a solve stalls or wanders on round-off), so the scene is refused
    at load with the reason."""
    from cable_sim.scene import SceneError, load_scene
    from pathlib import Path
    swing = Path(__file__).resolve().parents[2] / "scenes" / "cantilever_gravity.toml"
    with pytest.raises(SceneError, match="mechanism"):
        load_scene(swing, ["clamp.mode=\"position_axis\"", "cable.element=\"ancf3243\""])
