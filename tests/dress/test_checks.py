"""The checks a dress-pack engineer reads first: each warning is raised by the variant that
breaks its limit and by no other (the base scene warns for nothing).

References: the limits themselves (bend radius 7.5 d, a straight span, the URDF-style limits
of the links), and the rest-to-rest quintic's peak rate, 1.875 times its average.
"""

import copy

import pytest

from cable_sim.runs.job import run_job
from cable_sim.scene import SceneError
from cable_sim.scene.load import build_scene

# ancf3243 at 6 elements: its bend radius at the clips (62.6 mm) is ancf_cable's at 12
# (64.8 mm); ancf_cable at 6 gives 47 mm at clip b, a peak strain of 0.108, beyond small strain
BASE = {
    "scene": {"kind": "dynamic"},
    "cable": {"length": 0.36, "elements": 6, "element": "ancf3243", "section": "circle",
              "diameter": 0.01,
              "density": 1000.0, "youngs_modulus": 1e7, "shear_modulus": 4e6,
              "min_bend_radius": 0.03},
    "links": [{"name": "base"},
              {"name": "arm", "parent": "base", "joint": "joint_1", "type": "revolute",
               "origin": [0.0, 0.0, 0.5], "axis": [0.0, 1.0, 0.0], "mass": 10.0,
               "com": [0.3, 0.0, 0.0], "inertia": [0.1, 0.1, 0.1], "velocity_limit": 3.0}],
    "clips": [{"name": "a", "s": 0.0, "link": "base", "position": [-0.05, 0.0, 0.5]},
              {"name": "b", "s": 0.36, "link": "arm", "position": [0.25, 0.0, 0.0]}],
    "trajectory": {"joints": ["joint_1"], "times": [0.0, 1.0, 2.0],
                   "positions": [[0.0], [0.6], [0.0]]},
    "solver": {"dt": 2e-3, "error_estimate": "none"},
}


def _warnings(changes=(), raw=None):
    raw = copy.deepcopy(raw or BASE)
    for path, value in changes:
        node = raw
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    job = run_job(build_scene(raw, "checks"), life=False)
    return job.summary["warnings"], job.summary


def test_base_scene_warns_for_nothing():
    w, s = _warnings()
    assert w == []
    assert s["bending"]["min_bend_radius_m"] > 0.03
    assert "reaction:b:fx" in run_job(build_scene(BASE, "c"), life=False).columns


@pytest.mark.parametrize("changes, expect", [
    ([(("cable", "min_bend_radius"), 10.0)], "bend radius"),
    ([(("cable", "length"), 0.30), (("clips", 1, "s"), 0.30)], "is taut"),
    ([(("links", 1, "effort_limit"), 1.0)], "above its effort limit"),
    ([(("links", 1, "upper"), 0.5)], "beyond its limits"),
    # average rate 0.6 rad/s over each 1 s move, peak 1.875 x 0.6 = 1.125 rad/s
    ([(("links", 1, "velocity_limit"), 0.9)], "beyond its velocity limit"),
])
def test_each_variant_raises_its_warning_only(changes, expect):
    w, _ = _warnings(changes)
    assert len(w) == 1 and expect in w[0], w


def test_identical_placeholder_inertias_are_flagged():
    raw = copy.deepcopy(BASE)
    raw["links"][1]["mass"] = 2.0
    raw["links"][1]["inertia"] = [0.01, 0.01, 0.01]
    raw["links"].append({"name": "hand", "parent": "arm", "joint": "joint_2",
                         "type": "revolute", "origin": [0.5, 0.0, 0.0], "axis": [0, 1, 0],
                         "mass": 2.0, "inertia": [0.01, 0.01, 0.01]})
    raw["trajectory"] = {"joints": ["joint_1", "joint_2"], "times": [0.0, 1.0, 2.0],
                         "positions": [[0.0, 0.0], [0.6, 0.3], [0.0, 0.0]]}
    w, _ = _warnings(raw=raw)
    assert len(w) == 1 and "placeholder" in w[0]


def test_an_undriven_joint_is_held_with_a_notice_or_named():
    """The trajectory drives joint_1 only: joint_2 is held at its installation value with a
    one-line notice, or (robot.undriven = 'error') named in the error."""
    raw = copy.deepcopy(BASE)
    raw["links"].append({"name": "hand", "parent": "arm", "joint": "joint_2",
                         "type": "revolute", "origin": [0.5, 0.0, 0.0], "axis": [0, 1, 0]})
    raw["mount"] = {"joints": ["joint_2"], "positions": [0.2]}
    job = run_job(build_scene(raw, "held"), life=False)
    assert job.summary["notices"] == [
        "joints joint_2 have no motion in the trajectory: held at their installation values "
        "(joint_2 = 0.2; mount.joints, mount.positions)"]
    raw["robot"] = {"undriven": "error"}
    with pytest.raises(SceneError, match="does not drive joint.s. joint_2"):
        run_job(build_scene(raw, "held"), life=False)


def test_kr16_route_with_a_fixed_forearm_clip_refuses_an_element_without_twist():
    """With the forearm guide ring made a fixed clip, axis 6 twists the hose between it and the
    flange bracket (the bracket's direction is the A6 axis: a quarter turn at A6 = 90
    degrees): ancf_cable is refused with the clips named."""
    from cable_sim.scene import load_scene
    from cable_sim.runs.build import build
    clips = ('clips=[{name = "forearm_clip", s = 0.25, link = "link_4", mode = "fixed", '
             'position = [-0.26, 0.0, 0.16], tangent = [1.0, 0.0, 0.0]}, '
             '{name = "flange", s = 0.84, link = "link_6", mode = "fixed", '
             'position = [0.28, 0.0, 0.055], tangent = [1.0, 0.0, 0.0]}]')
    sc = load_scene("scenes/kr16_dresspack.toml", ["cable.element=ancf_cable", clips])
    with pytest.raises(SceneError, match="twists the cable between clips 'forearm_clip' and "
                       "'flange' by up to 90 degrees"):
        build(sc)
