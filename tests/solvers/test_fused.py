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
}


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
            B, g = np.empty_like(B1), np.empty_like(g1)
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
