"""Issue 17's bad inputs, one test each (cheap 0.05 s scenes): the README's promise is exit
0 with a correct result, exit 2 with one line naming the file and key (or sample, element,
option), or exit 3 for a solver that cannot go on; never a traceback or a hang.

References: the README's "Bad input" contract; the cases are the issue's reproductions.
"""

import json
import math

import numpy as np
import pytest

from tests.cli.conftest import URDF, cli, one_line_error


# --- outputs that cannot be written: checked before the simulation -------------------

@pytest.mark.parametrize("out, needle", [
    ("afile", "is a file, not a folder"),
    ("afile/x", "afile/x"),
    ("/proc/cable-sim-x", "/proc"),
    ("/dev/null", "is a file, not a folder"),
])
def test_unwritable_out_is_one_line_before_the_run(inputs, out, needle):
    (inputs / "afile").write_text("x")
    rc, stdout, err = cli("run", "sw.toml", "--quiet", "--out", out)
    assert rc == 2
    one_line_error(err, "--out", needle)
    assert stdout == ""           # nothing was simulated


@pytest.mark.parametrize("rrd, needle", [("adir", "is a folder"), ("/proc/x.rrd", "/proc")])
def test_unwritable_rerun_is_one_line_before_the_run(inputs, rrd, needle):
    (inputs / "adir").mkdir()
    rc, stdout, err = cli("life", "p.toml", "--quiet", "--rerun", rrd)
    assert rc == 2
    one_line_error(err, "--rerun", needle)
    assert stdout == ""


def test_out_folder_holds_one_complete_run_and_a_failure_clears_it(inputs):
    """Reference: the files a run writes.  A second run into the folder replaces them all
    (summary.json last); a run that then fails leaves no stale results, and says why."""
    rc, _, err = cli("life", "p.toml", "--quiet", "--out", "o")
    assert rc == 0, err
    names = {"summary.json", "history.csv", "history.json", "frames.npz"}
    assert {p.name for p in (inputs / "o").iterdir()} == names
    first = json.loads((inputs / "o" / "summary.json").read_text())
    rc, _, err = cli("run", "p.toml", "--quiet", "--out", "o")       # no life: no damage
    assert rc == 0
    assert "life_repeats" not in json.loads((inputs / "o" / "summary.json").read_text())
    assert "life_repeats" in first
    assert "damage:elem1_top" not in (inputs / "o" / "history.csv").read_text().split("\n")[0]
    rc, _, err = cli("run", "p.toml", "--quiet", "--out", "o", "--set", "cable.length=-1")
    assert rc == 2
    assert {p.name for p in (inputs / "o").iterdir()} == {"failed.json"}
    assert "cable.length" in json.loads((inputs / "o" / "failed.json").read_text())["error"]


def test_history_json_reproduces_the_life_with_cable_sim_fatigue(inputs):
    """Reference: the life table of ``cable-sim life``; history.json's command on the
    counted:<point> column (the scaled quantity) gives the same lives."""
    rc, _, err = cli("life", "p.toml", "--quiet", "--out", "o", "--json")
    assert rc == 0, err
    summary = json.loads((inputs / "o" / "summary.json").read_text())
    meta = json.loads((inputs / "o" / "history.json").read_text())
    assert meta["columns"]["counted:elem1_top"].startswith("Pa, what the life counts")
    assert "before fatigue.stress_factor" in meta["columns"]["abs_max_principal:elem1_top"]
    cmd = meta["life"]["reproduce"].split()
    assert cmd[:2] == ["cable-sim", "fatigue"]
    cmd[2] = str(inputs / "o" / "history.csv")
    rc, out, err = cli(*cmd[1:], "--json")
    assert rc == 0, err
    got = json.loads(out)["life_repeats"]
    for m, v in summary["life_repeats"]["elem1_top"].items():
        assert got[m] == pytest.approx(v, rel=1e-7)   # history.csv has 10 digits; life ~ S^11


# --- scene values -----------------------------------------------------------------------

@pytest.mark.parametrize("setting, needle", [
    ("solver.dt=1e-300", "solver.dt"),
    ("solver.dt=1.0", "solver.dt"),
    ("cable.elements=100000000", "cable.elements"),
    ("cable.elements=1e20", "cable.elements"),
    ("cable.length=1e308", "cable.length"),
    ("scene.gravity=[0,0,1e300]", "scene.gravity"),
    ("cable.curvature=1e6", "cable.curvature"),
    ("clamp.ramp=-1", "clamp.ramp"),
])
def test_bad_scene_values_name_the_key(inputs, setting, needle):
    rc, _, err = cli("run", "sw.toml", "--quiet", "--set", setting)
    assert rc == 2
    one_line_error(err, "sw.toml", needle)


def test_deeply_nested_toml_is_an_error(inputs):
    (inputs / "deep.toml").write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    rc, _, err = cli("run", "deep.toml")
    assert rc == 2
    one_line_error(err, "deep.toml", "nested")


def test_largest_mesh_runs(inputs):
    """Reference: MAX_ELEMENTS.  The bound's mesh builds, solves its installed state and
    steps on the banded path (a long unloaded cable, so elements stay slender; 2 steps);
    one more element is a key error, not a run that exhausts memory or the solver."""
    from cable_sim.scene.sections import MAX_ELEMENTS
    rc, out, err = cli("run", "sw.toml", "--json", "--set", f"cable.elements={MAX_ELEMENTS}",
                       "--set", f"cable.length={MAX_ELEMENTS * 0.1}", "--set", "scene.duration=0.002",
                       "--set", "scene.gravity=[0,0,0]", "--set", "clamp.motion=fixed",
                       "--set", "solver.max_strain=10")
    assert rc == 0, err
    s = json.loads(out)
    assert s["steps"] == 2 and s["solver"]["linear"] == "banded"
    rc, _, err = cli("run", "sw.toml", "--set", f"cable.elements={MAX_ELEMENTS + 1}")
    assert rc == 2
    one_line_error(err, "cable.elements", f"<= {MAX_ELEMENTS}")


def test_axial_compression_beyond_the_material_model_stops_the_run(inputs):
    """Reference: the St. Venant-Kirchhoff material's validity.  A -1e8 N axial tip load
    once ended with the tip 3 m behind the clamp (exit 0); now exit 3 naming time, point
    and strain."""
    rc, _, err = cli("run", "sw.toml", "--quiet", "--set", "load.tip_force=[-1e8,0,0]")
    assert rc == 3
    assert "t=0 s" in err and "strain" in err and "elem" in err and "solver.max_strain" in err


def test_moderate_strain_is_flagged_in_the_summary(inputs):
    rc, out, err = cli("run", "sw.toml", "--json", "--set", "solver.max_strain=5",
                       "--set", "load.tip_force=[0,0,-4000]")
    assert rc == 0, err
    s = json.loads(out)
    assert s["peak_strain"]["value"] > 0.1
    assert s["warnings"] and "beyond small strain" in s["warnings"][0]


def test_output_thinning_does_not_thin_the_count(inputs):
    """Reference: the same run with output_every = 1.  Counting uses every step."""
    lives = []
    for every in (1, 100000000):
        rc, out, err = cli("life", "p.toml", "--json", "--set", f"solver.output_every={every}")
        assert rc == 0, err
        lives.append(json.loads(out)["life_repeats"])
    assert lives[0] == lives[1]


@pytest.mark.parametrize("setting, needle", [
    ("fatigue.Sd=-1", "fatigue.Sd"), ("fatigue.m2=-1", "fatigue.m2"),
    ("fatigue.stress_factor=-1", "fatigue.stress_factor"),
])
def test_negative_fatigue_values_are_errors(inputs, setting, needle):
    rc, _, err = cli("life", "p.toml", "--quiet", "--set", setting)
    assert rc == 2
    one_line_error(err, "p.toml", needle)


def test_zero_lives_have_a_zero_relative_error_not_nan(inputs):
    """Reference: a main run and companion that agree (both zero lives: static failure
    of a steel-stiff cable) have a relative difference of 0, not NaN."""
    from cable_sim.runs.job import relative_difference
    assert relative_difference(0.0, 0.0, 1 / 3) == 0.0
    assert relative_difference(math.inf, math.inf, 1 / 3) == 0.0
    assert relative_difference(0.0, 5.0, 1 / 3) == math.inf
    rc, out, err = cli("life", "p.toml", "--json", "--set", "cable.youngs_modulus=2e11",
                       "--set", "cable.shear_modulus=1e11",
                       "--set", "solver.error_estimate=step_doubling")
    assert rc == 0, err
    s = json.loads(out)
    assert s["error_estimate"]["life_rel"] is not None


# --- trajectories -----------------------------------------------------------------------

@pytest.mark.parametrize("csv, needle", [
    ("t\n0\n0.05\n", "names no joints"),
    ("t,joint_1\n0,0\n1e300,0.01\n", "1e+300"),
    (b"t,joint_1\n0,0\n0.05,0.\xff1\n", "not UTF-8"),
])
def test_bad_trajectory_csv_names_the_csv(inputs, csv, needle):
    p = inputs / "bad.csv"
    p.write_bytes(csv if isinstance(csv, bytes) else csv.encode())
    rc, _, err = cli("run", "p.toml", "--quiet", "--set", "trajectory.csv=bad.csv")
    assert rc == 2
    line = one_line_error(err, "bad.csv", needle)
    assert "p.toml: /" not in line or "bad.csv" in line


def test_blank_first_line_of_a_csv_is_skipped(inputs):
    (inputs / "blank.csv").write_text("\nt,joint_1\n0,0\n0.05,0.001\n")
    rc, _, err = cli("run", "p.toml", "--quiet", "--set", "trajectory.csv=blank.csv")
    assert rc == 0, err


def test_trajectory_csv_that_is_a_folder(inputs):
    (inputs / "adir").mkdir()
    rc, _, err = cli("run", "p.toml", "--quiet", "--set", "trajectory.csv=adir")
    assert rc == 2
    one_line_error(err, "trajectory.csv", "folder")


@pytest.mark.parametrize("old, new, needle", [
    ("times = [0.0, 1.0, 2.0, 3.0, 4.0]", 'times = ["a", 1.0, 2.0, 3.0, 4.0]', "trajectory.times"),
    ("times = [0.0, 1.0, 2.0, 3.0, 4.0]", "times = [nan, 1.0, 2.0, 3.0, 4.0]", "trajectory.times"),
    ('interpolation = "auto"', 'interpolation = "auto"\nvelocities = [[0.0], [0.1]]',
     "trajectory.velocities has 2 rows for 5"),
    ('interpolation = "auto"', 'interpolation = "cubic"\nbag = "missing.mcap"', "trajectory.bag"),
])
def test_bad_waypoints_name_the_key(inputs, old, new, needle):
    p = inputs / "p.toml"
    text = p.read_text()
    assert old in text
    p.write_text(text.replace(old, new))
    rc, _, err = cli("run", "p.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "p.toml", needle)


def test_repeating_trajectory_that_does_not_close_names_the_scene_and_joint(inputs):
    p = inputs / "p.toml"
    p.write_text(p.read_text().replace("[0.3], [0.0]]", "[0.3], [0.1]]")
                 .replace("repeat = 1", "repeat = 2")
                 .replace('interpolation = "auto"', 'interpolation = "cubic"'))
    rc, _, err = cli("run", "p.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "p.toml", "joint_1", "does not end where it starts")


def test_free_joint_is_named(inputs):
    p = inputs / "p.toml"
    p.write_text(p.read_text().replace("[trajectory]", """[[links]]
name = "fore"
parent = "arm"
joint = "joint_2"
type = "revolute"
origin = [0.6, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
mass = 1.0
com = [0.1, 0.0, 0.0]
inertia = [0.01, 0.01, 0.01]

[trajectory]"""))
    rc, _, err = cli("run", "p.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "p.toml", "joint_2")
    assert "Warning" not in err


# --- URDF -------------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, needle", [
    ('<child link="arm"/>', "", "<child"),
    ('<mass value="10"/>', "<mass/>", "<mass>"),
    ('<mass value="10"/>', '<mass value="-10"/>', "mass"),
    ('<origin xyz="0 0 0.5"/>', '<origin xyz="a b c"/>', "xyz='a b c'"),
    ('<origin xyz="0 0 0.5"/>', '<origin xyz="0 0.5"/>', "xyz='0 0.5'"),
    ('<axis xyz="0 1 0"/>', '<axis xyz="nan 1 0"/>', "<axis>"),
    ("</robot>", '<joint name="j2" type="fixed"><parent link="arm"/><child link="base"/>'
                 "</joint></robot>", "loop"),
])
def test_bad_urdf_names_the_urdf_and_element(inputs, old, new, needle):
    assert old in URDF
    (inputs / "robot.urdf").write_text(URDF.replace(old, new))
    rc, _, err = cli("run", "pu.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "robot.urdf", needle)


def test_urdf_that_is_a_folder(inputs):
    (inputs / "robot.urdf").unlink()
    (inputs / "robot.urdf").mkdir()
    rc, _, err = cli("run", "pu.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "robot.urdf", "folder")


# --- bags -------------------------------------------------------------------------------

@pytest.fixture
def bag(inputs):
    """A recording of the paper motion's first 0.05 s at 100 Hz as a /joint_states bag."""
    from ros_node.bag import write_trajectory_bag
    t = 1.0 + np.arange(6) / 100
    write_trajectory_bag(inputs / "run0", t, ["joint_1"], [[0.01 * (x - 1)] for x in t],
                         kind="joint_states")
    return inputs / "run0"


def _damage(bag, how):
    import shutil
    mcap = next(bag.glob("*.mcap"))
    if how == "flip":
        b = bytearray(mcap.read_bytes())
        for i in range(len(b) // 3, len(b) // 3 + 300, 7):
            b[i] ^= 0xFF
        mcap.write_bytes(bytes(b))
    elif how == "zero":
        b = bytearray(mcap.read_bytes())
        n = len(b)
        b[n // 4: n // 2] = bytes(n // 2 - n // 4)
        mcap.write_bytes(bytes(b))
    elif how == "yaml":
        (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n  : :")
    elif how == "list":
        (bag / "metadata.yaml").write_text("- a\n- b\n")
    elif how.startswith("trunc"):
        b = mcap.read_bytes()
        mcap.write_bytes(b[: len(b) * int(how[5:]) // 100])
    elif how == "missing":
        shutil.rmtree(bag)


@pytest.mark.parametrize("how", ["flip", "zero", "yaml", "list", "trunc10", "trunc30",
                                 "trunc50", "missing"])
def test_damaged_bag_is_one_line_naming_the_bag(bag, how):
    _damage(bag, how)
    rc, _, err = cli("run", "p.toml", "--quiet", "--trajectory", "run0", "--topic",
                     "/joint_states")
    assert rc in (0, 2), err
    if rc == 2:
        line = one_line_error(err, "run0")
        if how.startswith("trunc"):
            assert "truncated" in line


def test_bag_content_errors_name_the_bag(bag, inputs):
    from ros_node.bag import write_trajectory_bag
    write_trajectory_bag(inputs / "wrong", [1.0, 1.01, 1.02], ["wrist"], [[0.0], [0.1], [0.2]],
                         kind="joint_states")
    rc, _, err = cli("run", "p.toml", "--quiet", "--trajectory", "wrong", "--topic",
                     "/joint_states")
    assert rc == 2
    one_line_error(err, "wrong /joint_states", "wrist")


def test_scene_bag_key_missing_file(inputs):
    p = inputs / "p.toml"
    p.write_text(p.read_text().replace('interpolation = "auto"',
                                       'interpolation = "auto"\nbag = "missing.mcap"'))
    rc, _, err = cli("run", "p.toml", "--quiet")
    assert rc == 2
    one_line_error(err, "trajectory.bag", "missing.mcap")


# --- cable-sim fatigue ------------------------------------------------------------------

H = "t,s\n0,0\n1,100e6\n2,-50e6\n3,80e6\n4,-20e6\n5,0\n"
BASQUIN = "m=5,Sc=100e6,Nc=1e6"


@pytest.mark.parametrize("args, needle", [
    (["--basquin", "m=nan,Sc=100,Nc=1e6"], "m must be finite"),
    (["--basquin", "m=inf,Sc=100,Nc=1e6"], "m must be finite"),
    (["--basquin", "m=5,Sc=inf,Nc=1e6"], "Sc must be finite"),
    (["--basquin", "m=5,Sc=100,Nc=inf"], "Nc must be finite"),
    (["--basquin", "m=5,Sc=100,Nc=1e6,Sd=nan"], "Sd must be finite"),
    (["--basquin", "m=5,Sc=100,Nc=1e6,Sd=1,m2=nan"], "m2 must be finite"),
    (["--basquin", BASQUIN, "--Su", "nan"], "--Su"),
    (["--basquin", BASQUIN, "--Sy", "nan"], "--Sy"),
    (["--basquin", BASQUIN, "--scale", "nan"], "--scale"),
    (["--basquin", BASQUIN, "--scale", "inf"], "--scale"),
    (["--basquin", BASQUIN, "--hysteresis", "nan"], "--hysteresis"),
    (["--basquin", BASQUIN, "--methods", "goodman"], "--Su"),
    (["--basquin", BASQUIN, "--start", "nan"], "--start"),
])
def test_fatigue_options_are_checked(inputs, args, needle):
    (inputs / "h.csv").write_text(H)
    rc, _, err = cli("fatigue", "h.csv", "--column", "s", *args)
    assert rc == 2
    one_line_error(err, needle)


@pytest.mark.parametrize("text, needle", [
    ("t,s\n0,0\n1,1e8\nnan,-5e7\n3,8e7\n4,0\n", "line 4"),
    ("t,s\n0,0\n1,1e8\n2,-5e7\ninf,8e7\n", "line 5"),
    ("t,s\n0,0\n1,1e8\n2,nan\n", "line 4"),
])
def test_fatigue_history_rows_must_be_finite(inputs, text, needle):
    (inputs / "h.csv").write_text(text)
    rc, _, err = cli("fatigue", "h.csv", "--column", "s", "--basquin", BASQUIN)
    assert rc == 2
    one_line_error(err, "h.csv", needle)


# --- batches ----------------------------------------------------------------------------

def test_batch_manifest_not_utf8(inputs):
    (inputs / "m.toml").write_bytes(b'[batch]\nscene = "p.toml"\n# \xff\n')
    rc, _, err = cli("batch", "m.toml", "--quiet")
    assert rc == 2
    assert "m.toml" in err and "UTF-8" in err and len(err.strip().splitlines()) == 1
