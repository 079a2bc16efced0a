"""Dynamics: natural frequency, energy conservation, stiff and extreme cases, failures."""

from pathlib import Path

import numpy as np
import pytest

from benchmarks.extreme_cases import CASES, run_case
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.generalized_alpha import GeneralizedAlpha
from cable_sim.solvers.statics import solve_static

from tests.helpers import E, I_BEND, L, RHO, W, H, cantilever, tip_load, total_energy

SWING = Path(__file__).resolve().parents[2] / "scenes" / "cantilever_swing.toml"


def test_first_bending_frequency_of_free_vibration():
    """Reference: f1 = (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)) (Euler-Bernoulli)."""
    cab, md = cantilever(8, tip_load(1.0))
    st = solve_static(md)
    md.loads[:] = 0.0  # release
    ig = GeneralizedAlpha(md, rho_inf=1.0, tol=1e-10)
    f_ref = 1.8751**2 / (2 * np.pi) * np.sqrt(E * I_BEND / (RHO * W * H * L**4))
    dt = 1.0 / f_ref / 400
    s = ig.initial_state(st.q)
    t, z = [], []
    for _ in range(int(3.2 / f_ref / dt)):
        s = ig.step(s, dt)
        t.append(s.t)
        z.append(s.q[cab.n - 10])
    t, z = np.array(t), np.array(z)
    i = np.where((z[:-1] < 0) & (z[1:] >= 0))[0]
    crossings = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    f = 1.0 / np.diff(crossings).mean()
    print(f"\nf1 = {f:.4f} Hz, reference {f_ref:.4f} Hz")
    assert f == pytest.approx(f_ref, rel=0.01)


def test_energy_of_free_swing_is_conserved_without_damping():
    """Reference: total energy is constant for a conservative system (rho_inf = 1,
    trapezoidal limit of generalized-alpha); a pinned cable swings from horizontal for 5 s."""
    cab, md = cantilever(3, gravity=[0, 0, -9.81], mode="position")
    ig = GeneralizedAlpha(md, rho_inf=1.0, tol=1e-10)
    s = ig.initial_state(cab.q_ref)
    e0 = total_energy(cab, md, s.q, s.v)
    energies, kinetic = [], []
    for _ in range(5000):
        s = ig.step(s, 1e-3)
        energies.append(total_energy(cab, md, s.q, s.v))
        kinetic.append(0.5 * s.v @ md.M @ s.v)
    drift = np.max(np.abs(np.array(energies) - e0)) / max(kinetic)
    print(f"\nenergy drift over 5 s: {100 * drift:.4f} % of the peak kinetic energy")
    assert drift < 0.005


def test_numerical_damping_dissipates_with_rho_below_one():
    """Reference: generalized-alpha with rho_inf < 1 never adds energy (Chung-Hulbert)."""
    cab, md = cantilever(3, gravity=[0, 0, -9.81], mode="position")
    ig = GeneralizedAlpha(md, rho_inf=0.5)
    s = ig.initial_state(cab.q_ref)
    e0 = total_energy(cab, md, s.q, s.v)
    for _ in range(2000):
        s = ig.step(s, 1e-3)
    assert total_energy(cab, md, s.q, s.v) <= e0 + 1e-9


@pytest.mark.parametrize("name", [n for n in CASES if n != "1000 s ringing"])
def test_stiff_and_extreme_cases_run_stable_or_stop_clearly(name):
    """Each case runs with finite, bounded energy or stops with a SolverError (README table)."""
    r = run_case(SWING, CASES[name], duration=0.6)
    assert r["status"] in ("stable", "stopped"), r
    if r["status"] == "stopped":
        assert "t=" in r["message"]


def test_long_ringing_stays_bounded():
    """The ring-down after the swing (20 s here; 1000 s in the README table) stays bounded
    and loses energy through damping."""
    r = run_case(SWING, ["solver.output_every=50"], duration=20.0)
    assert r["status"] == "stable"
    assert r["final_energy_J"] < r["max_energy_J"]


def test_divergent_solve_stops_with_error_naming_time_and_step():
    """A crushing axial tip load (1e8 N, with a lateral kick) has no nearby solution: the
    stepper halves its step, then raises a SolverError naming the time and the step size."""
    def crush(cab):
        f = np.zeros(cab.n)
        f[cab.n - 12], f[cab.n - 10] = -1e8, 1e7
        return f
    cab, md = cantilever(3, crush)
    ig = GeneralizedAlpha(md, rho_inf=0.8, max_halvings=3)
    s = ig.initial_state(cab.q_ref)
    with pytest.raises(SolverError, match=r"t=.*dt="):
        for _ in range(10):
            s = ig.step(s, 1e-3)
    assert ig.stats["rejected_steps"] == 4


@pytest.mark.parametrize("overrides", [
    [],                                                      # full clamp, swing
    ["solver.dt=0.02"],                                      # steps halved
])
def test_compiled_stepper_follows_the_numpy_reference(overrides):
    """Reference: the Python generalized-alpha attempt (numpy kernels, numpy Newton loop);
    the compiled path (numba kernels, fused Newton loop) takes the same iterations,
    factorizations and rejections and reaches the same state."""
    from cable_sim.runs.build import build
    from cable_sim.scene import load_scene
    out = {}
    for kind in ("numba", "numpy"):
        scene = load_scene(SWING, overrides + [f"solver.kernels=\"{kind}\""])
        sim = build(scene)
        ig = sim.stepper
        if kind == "numpy":
            ig.compiled, ig._fused = False, False
        else:
            assert ig._fused
        s = ig.initial_state(sim.model.q0)
        dt = scene.solver.dt
        for _ in range(int(round(0.6 / dt))):
            s = ig.step(s, dt)
        out[kind] = (s, dict(ig.stats))
    # (Not with the position_axis clamp: it leaves a twist mechanism about the clamped
    # axis, along which the kernels' round-off drifts apart.)
    (a, sa), (b, sb) = out["numba"], out["numpy"]
    assert sa == sb
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)
    np.testing.assert_allclose(a.lam, b.lam, rtol=1e-6, atol=1e-6 * np.abs(b.lam).max())
