"""The compiled time loop against the per-step Python stepper (its reference), and its
frames, trajectories and constraint rows against the Python objects they encode."""

from pathlib import Path

import numpy as np
import pytest

from cable_sim.mechanics.trajectory import Trajectory
from cable_sim.runs.build import build
from cable_sim.runs.simulate import installed_state
from cable_sim.scene import load_scene
from cable_sim.solvers import _stepping_kernels as K
from cable_sim.solvers.fused import Program, advance, program_for

ROOT = Path(__file__).resolve().parents[2]
TIGHT = ["solver.tol=1e-10", "solver.constraint_tol=1e-10"]
CASES = {
    "swing, ancf_cable": ("cantilever_swing.toml", []),
    "swing, ancf3243": ("cantilever_swing.toml", ["cable.element=\"ancf3243\""]),
    "spin, ancf3333": ("cantilever_swing.toml", ["cable.element=\"ancf3333\"",
                                                "clamp.motion=\"spin\"", "clamp.rate=5.0",
                                                "clamp.axis=[0.0, 0.0, 1.0]"]),
    "position_axis clamp": ("cantilever_swing.toml", ["clamp.mode=\"position_axis\""]),
    "paper robot (link frames)": ("paper_robot.toml", ["trajectory.repeat=1"]),
    # the same scenes' larger meshes, banded (auto) and dense (forced)
    "paper robot, dense": ("paper_robot.toml", ["trajectory.repeat=1",
                                                "solver.linear=\"dense\""]),
    "swing 48 el, banded": ("cantilever_swing.toml", ["cable.elements=48"]),
    "swing 48 el, dense": ("cantilever_swing.toml", ["cable.elements=48",
                                                     "solver.linear=\"dense\""]),
    "swing 120 el, banded": ("cantilever_swing.toml", ["cable.elements=120"]),
    "swing 16 el ancf3243, banded": ("cantilever_swing.toml", ["cable.elements=16",
                                                              "cable.element=\"ancf3243\""]),
    "paper robot 60 el, banded": ("paper_robot.toml", ["trajectory.repeat=1",
                                                       "cable.elements=60"]),
}
#: the algebra each case runs with (Model's choice, or the scene's)
LINEAR = {"swing 48 el, banded": "banded", "swing 48 el, dense": "dense",
          "swing 120 el, banded": "banded", "paper robot 60 el, banded": "banded",
          "swing 16 el ancf3243, banded": "banded", "paper robot (link frames)": "banded",
          "paper robot, dense": "dense", "swing, ancf_cable": "dense"}


def _start(name):
    scene_file, ov = CASES[name]
    sc = load_scene(ROOT / "scenes" / scene_file, ov + TIGHT)
    sim = build(sc)
    st = installed_state(sc, sim)
    return sc, sim, sim.stepper.initial_state(st.q, sim.v0, 0.0)


@pytest.mark.parametrize("name", CASES)
def test_compiled_loop_equals_the_python_stepper(name):
    """Reference: GeneralizedAlpha.step one step at a time (same scene, Newton tolerances
    tight: the two are equal to round-off amplified by modified Newton's decisions, far
    below the tolerance; a step near round-off may be rejected by one and not the other)."""
    sc, sim, s0 = _start(name)
    assert sim.model.linear == LINEAR.get(name, sim.model.linear)
    prog = program_for(sim.stepper)
    assert prog is not None
    n = 300
    s_c, (t, q, v, lam, fc) = advance(sim.stepper, prog, s0, sc.solver.dt, n)
    _, ref, r0 = _start(name)
    s = r0
    for k in range(n):
        s = ref.stepper.step(s, sc.solver.dt)
        assert t[k] == pytest.approx(s.t, abs=1e-15)
        assert np.max(np.abs(q[k] - s.q)) < 1e-10
        if k % 50 == 0:   # the constraints' forces from the constraints' own Jacobians
            np.testing.assert_allclose(fc[k], sim.model.constraint_forces(q[k], t[k], lam[k]),
                                       rtol=1e-12, atol=1e-9 * np.max(np.abs(fc[k])))
    assert np.max(np.abs(s_c.q - s.q)) < 1e-10
    assert np.max(np.abs(sim.model.phi(s_c.q, s_c.t))) < 1e-9


@pytest.mark.parametrize("name", ["swing 48 el, banded", "paper robot 60 el, banded"])
def test_compiled_banded_loop_equals_the_numpy_stepper(name):
    """Reference: GeneralizedAlpha with compiled=False: its Newton residual in numpy
    (``M_sp @ qdd + J^T lam - Q``) and LAPACK's own band solve (dgbtrs) on the same
    factors, against the compiled loop's kernels (band_solve, band_product, B on its
    pattern).  Both converge to the tight tolerance; they differ by round-off amplified by
    modified Newton."""
    from cable_sim.solvers.generalized_alpha import GeneralizedAlpha
    sc, sim, s0 = _start(name)
    n = 100
    s_c, (t, q, v, lam, fc) = advance(sim.stepper, program_for(sim.stepper), s0,
                                      sc.solver.dt, n)
    _, ref, r0 = _start(name)
    sv = sc.solver
    py = GeneralizedAlpha(ref.model, rho_inf=sv.rho_inf, tol=sv.tol, newton=sv.newton,
                          constraint_tol=sv.constraint_tol, compiled=False)
    assert not py._fused and ref.model.linear == "banded"
    s = py.initial_state(r0.q, r0.v, 0.0)
    for k in range(n):
        s = py.step(s, sc.solver.dt)
        assert np.max(np.abs(q[k] - s.q)) < 1e-10
    assert py.stats["factorizations"] > 1


def test_frames_and_rows_equal_the_python_constraints():
    """Reference: Model.linear_system (each constraint's own rows) at several times."""
    for name in CASES:
        _, sim, _ = _start(name)
        md, prog = sim.model, Program(sim.model)
        F = len(prog.frames_list)
        for t in (0.0, 0.137, 0.5, 1.3, 2.9):
            B1, g1 = (x.copy() for x in md.linear_system(t))
            P, R = np.empty((F, 3)), np.empty((F, 3, 3))
            K.frame_poses(t, *prog.frames, prog.robot, prog.traj, P, R)
            B, g = np.zeros_like(B1), np.empty_like(g1)
            K.constraint_rows(P, R, *prog.rows, B, g)
            np.testing.assert_allclose(B, B1, atol=1e-14)
            np.testing.assert_allclose(g, g1, atol=1e-14)


@pytest.mark.parametrize("interpolation, repeat", [("quintic", 1), ("quintic", 3),
                                                   ("cubic", 1), ("cubic", 2)])
def test_compiled_trajectory_equals_the_python_one(interpolation, repeat):
    """Reference: Trajectory.__call__ (positions), inside, between repeats and after the end."""
    t = np.array([0.0, 0.4, 1.0, 1.7])
    P = np.array([[0.0, 0.1], [0.5, -0.2], [0.3, 0.4], [0.0, 0.1]])
    tr = Trajectory(["a", "b"], t, P, interpolation=interpolation, repeat=repeat)
    breaks, coef = tr.polynomial()
    out = np.empty(2)
    for x in np.linspace(-0.1, tr.duration + 0.5, 97):
        K.joint_positions(x, breaks, coef, tr.cycle_time, tr.repeat, tr.positions[-1], out)
        np.testing.assert_allclose(out, tr(x)[0], atol=1e-13)


def test_a_failed_step_keeps_the_steps_before_it(monkeypatch):
    """The compiled loop stops at a step it cannot converge and the Python stepper cannot
    take either: the SolverError carries the steps done and the last accepted state, equal
    to the same steps of a run that did not fail."""
    from cable_sim.solvers.errors import SolverError
    sc, sim, s0 = _start("swing, ancf_cable")
    prog = program_for(sim.stepper)
    dt = sc.solver.dt
    _, ref = advance(sim.stepper, prog, s0, dt, 12)
    real = K.run_steps

    def five_then_fail(n, *args):  # the kernel gives up after five steps
        code, k, t, it, prev = real(min(n, 5), *args)
        return (K.FAILED if code == K.DONE else code), k, t, it, prev

    def cannot(state, h):
        raise SolverError(f"step halved to nothing at t = {state.t:.6g} s")
    monkeypatch.setattr(K, "run_steps", five_then_fail)
    monkeypatch.setattr(sim.stepper, "step", cannot)
    with pytest.raises(SolverError, match="halved") as info:
        advance(sim.stepper, prog, s0, dt, 12)
    last, (T, Q, V, L, FC) = info.value.partial
    assert len(T) == 5 and last.t == pytest.approx(T[-1])
    np.testing.assert_allclose(Q, ref[1][:5], rtol=0, atol=1e-12)
    np.testing.assert_allclose(last.q, Q[-1], rtol=0, atol=0)
