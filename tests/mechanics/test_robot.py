"""Robot, rigid bodies, joints, drives and the bracket joint against hand-computed references."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import ellipk

from cable_sim.runs.build import build
from cable_sim.mechanics.frames import axis_angle
from cable_sim.mechanics.urdf import load_urdf
from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene, variant
from cable_sim.mechanics.strain import default_points
from cable_sim.runs.observers import PointRecorder
from cable_sim.mechanics.trajectory import TrajectoryError, validate_samples

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenes" / "paper_robot.toml"
DATA = Path(__file__).parent / "data"

ROBOT_SCENE = """
[scene]
kind = "dynamic"
duration = {duration}
gravity = [0.0, 0.0, -9.81]
[cable]
length = 0.1
elements = 1
width = 0.01
height = 0.01
density = 100.0
youngs_modulus = 1e8
shear_modulus = 5e7
origin = [0.0, 1.0, 0.0]
[[links]]
name = "base"
[[links]]
name = "arm"
parent = "base"
joint = "joint_1"
type = "revolute"
axis = [0.0, 1.0, 0.0]
mass = {mass}
com = [{d}, 0.0, 0.0]
inertia = [{I}, {I}, {I}]
[trajectory]
joints = {joints}
times = {times}
positions = {positions}
[attach]
start_link = "ground"
[solver]
dt = {dt}
rho_inf = 1.0
tol = 1e-11
"""


def _scene(tmp_path, name="s.toml", **kw):
    p = tmp_path / name
    p.write_text(ROBOT_SCENE.format(**kw))
    return load_scene(p)


def test_rigid_pendulum_period_matches_elliptic_integral(tmp_path):
    """Reference: exact period of a physical pendulum released from horizontal,
    T = 4 sqrt(I_O / (m g d)) K(sin^2(theta0 / 2)) (complete elliptic integral of the first
    kind, parameter m = k^2).  The cable is clamped elsewhere and does not touch the arm."""
    m, d, Ic = 2.0, 0.5, 0.05
    sc = _scene(tmp_path, duration=3.0, mass=m, d=d, I=Ic, joints="[]", times="[0.0, 10.0]",
                positions="[[], []]", dt=1e-3)
    sim = build(sc)
    ig = sim.stepper
    s = ig.initial_state(sim.model.q0, sim.v0, 0.0)
    body = sim.robot.bodies[0]
    z = []
    for _ in range(3000):
        s = ig.step(s, 1e-3)
        z.append(s.q[body.offset + 2])
    z = np.array(z)
    t = np.arange(1, 3001) * 1e-3
    # the com returns to the release height (z = 0) at both ends of the swing: local
    # maxima of z come every half period
    i = np.where((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:]))[0] + 1
    period = 2 * np.diff(t[i]).mean()
    IO = Ic + m * d * d
    exact = 4 * math.sqrt(IO / (m * 9.81 * d)) * ellipk(math.sin(math.pi / 4) ** 2)
    print(f"\npendulum period {period:.5f} s, exact {exact:.5f} s")
    assert period == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("mode", ["dynamic", "auto"])
def test_driving_torque_of_a_driven_arm_matches_hand_calculation(tmp_path, mode):
    """Reference: tau = I_O theta'' - m g d cos(theta) for an arm turning about the
    horizontal y axis (theta > 0 turns the arm down), from the drive's multiplier
    (dynamic body) or from inverse dynamics of the prescribed link (auto)."""
    from cable_sim.runs.observers import ReactionRecorder
    m, d, Ic = 10.0, 0.3, 0.1
    sc = _scene(tmp_path, duration=1.0, mass=m, d=d, I=Ic, joints='["joint_1"]',
                times="[0.0, 1.0]", positions="[[0.0], [0.8]]", dt=1e-3)
    # Index-3 generalized-alpha needs rho_inf < 1 for accurate multipliers (Arnold & Bruls
    # 2007); with rho_inf = 1 the algebraic variables are undamped and oscillate.
    sc = variant(sc, {"robot.mode": mode, "solver.rho_inf": 0.8})
    samples = []

    class Torque(ReactionRecorder):
        def __call__(self, sim, state):
            self.peaks = {}
            super().__call__(sim, state)
            samples.append((state.t, self.peaks["joint_1"]["peak_drive_torque"]))

    simulate(sc, setup=lambda sim: [Torque(sim)])
    from cable_sim.mechanics.trajectory import Trajectory
    traj = Trajectory(["joint_1"], [0.0, 1.0], [[0.0], [0.8]])
    IO = Ic + m * d * d
    worst = 0.0
    # skip the multipliers' start-up transient of the index-3 scheme (first 50 steps)
    for t, tau in samples[50:]:
        th, _, thdd = traj(t)
        ref = IO * thdd[0] - m * 9.81 * d * math.cos(th[0])
        worst = max(worst, abs(abs(tau) - abs(ref)) / (m * 9.81 * d))
    print(f"\n{mode}: worst torque error {worst:.2e} m g d")
    assert worst < 1e-4


def _strain_history(scene, overrides=()):
    rec = {}

    def setup(sim):
        chains = [(sh.length, sh.elements) for sh in sim.cable.shapes]
        rec["p"] = PointRecorder(sim.cable, default_points(chains, sim.cable.element.section))
        return [rec["p"]]
    summary, _, _ = simulate(scene, setup=setup)
    return summary, np.array(rec["p"].t), rec["p"].series("axial_strain")


def test_prescribed_and_dynamic_arm_give_the_same_strain_history():
    """The driven arm as a moving frame (no coordinates) and as a rigid body with a
    driving constraint model the same motion: same cable strain history to solver
    tolerance (the design's 'scene builds only what it needs' check)."""
    ov = ["trajectory.repeat=1", "solver.error_estimate=\"none\""]
    s_auto, t1, e_auto = _strain_history(load_scene(PAPER, ov + ["robot.mode=\"auto\""]))
    s_dyn, t2, e_dyn = _strain_history(load_scene(PAPER, ov + ["robot.mode=\"dynamic\""]))
    assert np.allclose(t1, t2)
    diff = np.max(np.abs(e_auto - e_dyn))
    print(f"\nmax strain difference prescribed vs dynamic: {diff:.3g} (peak {np.abs(e_auto).max():.3g})")
    assert diff < 1e-6 * max(1.0, np.abs(e_auto).max()) + 1e-8
    assert s_auto["max_constraint_violation"] < 1e-9
    assert s_dyn["max_constraint_violation"] < 1e-9


def test_bracket_on_spinning_body_equals_bracket_on_prescribed_rotating_frame(tmp_path):
    """A cable bracket-jointed (Eq. 9) to a body spun at constant rate by a drive gives
    the same strain as the cable bracket-jointed to the same rotation as a prescribed frame."""
    text = ROBOT_SCENE.format(duration=0.5, mass=1.0, d=0.0, I=0.01, joints='["joint_1"]',
                              times="[0.0, 0.25, 0.5]", positions="[[0.0], [1.25], [3.75]]",
                              dt=1e-3)
    text = text.replace('origin = [0.0, 1.0, 0.0]', 'origin = [0.0, 0.0, 0.0]')
    text = text.replace('axis = [0.0, 1.0, 0.0]', 'axis = [0.0, 0.0, 1.0]')
    text = text.replace('start_link = "ground"', 'start_link = "arm"\nstart_mode = "bracket"')
    p = tmp_path / "spin.toml"
    p.write_text(text.replace("times = [0.0, 0.25, 0.5]", "times = [0.0, 0.25, 0.5]\n"
                              "velocities = [[0.0], [10.0], [10.0]]"))
    # Newton converged far below the compared difference: the two models take different
    # iterates (and arithmetic), equal only to the solver's tolerance
    tight = ["solver.rho_inf=0.8", "solver.tol=1e-12", "solver.constraint_tol=1e-12"]
    a = _strain_history(load_scene(p, ["robot.mode=\"auto\""] + tight))
    b = _strain_history(load_scene(p, ["robot.mode=\"dynamic\""] + tight))
    assert np.abs(a[2]).max() > 1e-6   # the spin does strain the cable
    assert np.max(np.abs(a[2] - b[2])) < 1e-6 * np.abs(a[2]).max() + 1e-9


def test_urdf_forward_kinematics_matches_hand_computed_chain():
    """Reference: the chain composed by hand from the URDF's origins, axes and angles."""
    robot = load_urdf(DATA / "three_joint.urdf")
    q = {"j1": 0.7, "j2": -0.4, "j3": 0.15}
    st = robot.forward(q)
    Rz = axis_angle(np.array([0, 0, 1.0]), 0.7)
    Ry = axis_angle(np.array([0, 1.0, 0]), -0.4)
    p_turret = np.array([0, 0, 0.3])
    p_arm = p_turret + Rz @ np.array([0, 0, 0.2])
    R_arm = Rz @ Ry
    R_slider = R_arm @ axis_angle(np.array([0, 0, 1.0]), math.pi / 2)
    p_slider = p_arm + R_arm @ np.array([0.4, 0, 0]) + R_slider @ np.array([0, 0.15, 0])
    np.testing.assert_allclose(st["arm"].p, p_arm, atol=1e-14)
    np.testing.assert_allclose(st["arm"].R, R_arm, atol=1e-14)
    np.testing.assert_allclose(st["slider"].p, p_slider, atol=1e-14)
    np.testing.assert_allclose(st["slider"].R, R_slider, atol=1e-14)
    assert robot.velocity_limits() == {"j1": 2.0, "j2": 2.0, "j3": 0.5}
    assert robot.links["arm"].mass == 3.0


def test_forward_kinematics_velocities_match_finite_differences():
    """Reference: central differences of the URDF chain's positions and rotations."""
    robot = load_urdf(DATA / "three_joint.urdf")
    q0 = np.array([0.3, 0.5, 0.05])
    qd = np.array([0.7, -1.1, 0.2])
    names = ["j1", "j2", "j3"]
    st = robot.forward(dict(zip(names, q0)), dict(zip(names, qd)))
    h = 1e-6
    sp = robot.forward(dict(zip(names, q0 + h * qd)))
    sm = robot.forward(dict(zip(names, q0 - h * qd)))
    for link in ("arm", "slider"):
        np.testing.assert_allclose(st[link].v, (sp[link].p - sm[link].p) / (2 * h), atol=1e-8)
        Rdot = (sp[link].R - sm[link].R) / (2 * h)
        W = Rdot @ st[link].R.T
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], st[link].w, atol=1e-8)


@pytest.mark.parametrize("t, names, P, needle", [
    ([0.0, 1.0, 0.5], ["j1"], [[0], [1], [2]], "time is not increasing at sample 2"),
    ([0.0, 1.0], ["j1"], [[0], [float("nan")]], "sample 1 (t=1 s) has a non-finite position for joint 'j1'"),
    ([0.0, 1.0], ["jx"], [[0], [1]], "unknown joint 'jx'"),
    ([0.0, 1.0], ["j1"], [[0], [1]], "joints missing: j2"),
    ([0.0, 0.1], ["j1", "j2"], [[0, 0], [0.5, 0]], "joint 'j1' jumps at sample 1"),
])
def test_bad_trajectories_name_sample_and_joint(t, names, P, needle):
    """Bad waypoints are TrajectoryErrors naming the sample and the joint."""
    required = ["j1", "j2"] if "missing" in needle else names
    with pytest.raises(TrajectoryError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        validate_samples(t, names, P, known_joints={"j1", "j2"}, required_joints=required,
                         velocity_limits={"j1": 2.0})


def test_paper_scene_summary_has_joint_reactions_and_tight_constraints():
    """`cable-sim run scenes/paper_robot.toml --json` adds joint_reactions; |phi| < 1e-9."""
    import json
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "cable_sim.cli", "run", str(PAPER), "--json",
                        "--set", "trajectory.repeat=1", "--set", "solver.error_estimate=\"none\""],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    jr = s["joint_reactions"]
    assert {"start_clamp", "end_bracket", "joint_1"} <= set(jr)
    assert jr["joint_1"]["peak_drive_torque"] > 10.0   # the 10 kg arm needs tens of N m
    assert s["max_constraint_violation"] < 1e-9


def test_fast_bracket_rows_equal_the_generic_dot_constraint():
    """Reference: DotConstraint.linear_rows (the generic derivation) for a bracket on a
    prescribed moving frame, at several times of the paper scene's motion."""
    from cable_sim.mechanics.constraints.dot import DotConstraint
    sim = build(load_scene(PAPER))
    con = next(c for c in sim.model.constraints if c.name == "end_bracket")
    for t in (0.0, 0.37, 1.5, 2.9):
        B1, g1 = con.linear_rows(t)
        B2, g2 = DotConstraint.linear_rows(con, t)
        np.testing.assert_allclose(B1, B2, atol=1e-14)
        np.testing.assert_allclose(g1, g2, atol=1e-14)
