"""A torsion-free element refuses a scene that turns its cable about its own axis."""

from pathlib import Path

import pytest

from cable_sim.runs.build import build
from cable_sim.runs.twist import TWIST_LIMIT, check_twist, twist_angles
from cable_sim.scene import SceneError, load_scene

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SPIN = ["clamp.motion=\"spin\"", "clamp.axis=[1,0,0]", "clamp.rate=2.0", "clamp.ramp=0.5",
        "scene.duration=1.0"]


def test_a_clamp_spinning_about_the_cable_is_refused_for_ancf_cable():
    """Reference: the spin profile's angle, rate (t - ramp / 2) after the ramp: 2 x 0.75 rad
    at 1 s, 86 deg."""
    sc = load_scene(SCENES / "cantilever_swing.toml", SPIN)
    sim = build(sc)
    t, ((name, _, phi),) = twist_angles(sim, 1.0)
    assert name == "clamp" and phi[-1] == pytest.approx(1.5, rel=1e-3)
    with pytest.raises(SceneError, match=r"turn 86 deg about its own axis at clamp.*ancf3333"):
        check_twist(sc, sim, 1.0)
    sc = load_scene(SCENES / "cantilever_swing.toml", SPIN + ["cable.element=\"ancf3333\""])
    check_twist(sc, build(sc), 1.0)                       # it has a twist coordinate


def test_a_swing_across_the_cable_and_the_paper_robot_pass():
    """The swing turns the clamp about y, across the cable along x: no twist; nor does the
    paper's arm, turning about y with the cable along x."""
    for name in ("cantilever_swing.toml", "paper_robot.toml"):
        sc = load_scene(SCENES / name)
        sim = build(sc)
        _, found = twist_angles(sim, 4.0)
        assert all(abs(phi).max() < 1e-9 for _, _, phi in found)
        check_twist(sc, sim, 4.0)


def test_a_wrist_turning_about_the_cable_at_its_bracket_is_refused(tmp_path):
    """The paper robot with its arm's joint axis along the cable (x): the bracket turns
    0.6 rad about the cable relative to the base clamp."""
    text = (SCENES / "paper_robot.toml").read_text()
    arm = text.index('name = "arm"')
    i = text.index("axis = [0.0, 1.0, 0.0]", arm)
    p = tmp_path / "wrist.toml"
    p.write_text(text[:i] + "axis = [1.0, 0.0, 0.0]" + text[i + len("axis = [0.0, 1.0, 0.0]"):])
    sc = load_scene(p)
    sim = build(sc)
    _, found = twist_angles(sim, 4.0)
    rel = dict((n, phi) for n, _, phi in found)
    assert abs(rel["end_bracket"] - rel["start_clamp"]).max() == pytest.approx(0.6, rel=1e-3)
    assert 0.6 > TWIST_LIMIT
    with pytest.raises(SceneError, match="start_clamp and end_bracket"):
        check_twist(sc, sim, 4.0)
