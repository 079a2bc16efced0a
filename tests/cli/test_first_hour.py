"""Issue 18: a new user's first hour, one test per item (commands that work as printed,
recorded motions that are not distorted, lives in hours, progress everywhere).

References are named per test: the waypoint scene for a recording of its own motion, the
scene's keys for ``cable-sim fatigue --scene``, hand arithmetic for hours and years.
"""

import json
import re
import tomllib

import numpy as np
import pytest

from tests.cli.conftest import ROOT, SCENES, cli, one_line_error

#: The paper's motion cut to one 1 s cycle (0.25 s moves), dt 2 ms: cheap, same shape.
FAST = ["--set", "trajectory.times=[0.0, 0.25, 0.5, 0.75, 1.0]", "--set", "trajectory.repeat=1",
        "--set", "solver.dt=2e-3", "--set", "solver.error_estimate=none"]


def _recording(folder, rate=100.0):
    """The fast cycle sampled at ``rate`` Hz, as the README makes a recording."""
    from cable_sim.mechanics.trajectory import Trajectory
    from cable_sim.scene import load_scene
    from ros_node.bag import write_trajectory_bag
    tr = load_scene(SCENES / "paper_robot.toml", [("trajectory.times", [0, .25, .5, .75, 1])]
                    ).trajectory
    q = Trajectory(tr.joints, tr.times, tr.positions)
    t = np.arange(int(rate) + 1) / rate
    return write_trajectory_bag(folder / "run0", 1.0 + t, ["joint_1"], [q(x)[0] for x in t],
                                kind="joint_states")


def test_recorded_motion_gives_the_waypoint_scenes_torque_and_life(inputs):
    """Reference: the waypoint scene.  Its motion sampled at 100 Hz and read from a bag is
    interpolated through the samples (not stopped at each): drive torque and critical life
    within 2 %.  (The full paper scene: 29.92 against 29.92 N m, 7428 h against 7428 h.)"""
    _recording(inputs)
    paper = SCENES / "paper_robot.toml"
    rc, out, err = cli("life", paper, *FAST, "--json")
    assert rc == 0, err
    ref = json.loads(out)
    rc, out, err = cli("life", paper, *FAST, "--json", "--trajectory", "run0", "--topic",
                       "/joint_states")
    assert rc == 0, err
    got = json.loads(out)
    assert got["trajectory"]["interpolation"] == "cubic"
    assert ref["trajectory"]["interpolation"] == "quintic"
    drive = lambda s: s["joint_reactions"]["joint_1"]["peak_drive_torque"]  # noqa: E731
    assert drive(got) == pytest.approx(drive(ref), rel=0.02)
    crit = ref["critical_point"]
    assert got["critical_point"] == crit
    assert got["life_hours"][crit]["goodman"] == pytest.approx(
        ref["life_hours"][crit]["goodman"], rel=0.02)
    # rest-to-rest moves between the samples (the old default) are far off
    rc, out, err = cli("life", paper, *FAST, "--json", "--trajectory", "run0", "--topic",
                       "/joint_states", "--set", "trajectory.interpolation=quintic")
    assert drive(json.loads(out)) > 1.5 * drive(ref)


def test_repeat_of_a_recording_is_stated(inputs):
    _recording(inputs)
    rc, out, err = cli("run", SCENES / "paper_robot.toml", *FAST, "--set", "trajectory.repeat=2",
                       "--trajectory", "run0", "--topic", "/joint_states", "--quiet")
    assert rc == 0, err
    line = next(ln for ln in out.splitlines() if ln.startswith("trajectory"))
    assert "101 samples over 1 s" in line and "cubic spline" in line
    assert "repeated 2 times (trajectory.repeat" in line and "1 s cycle" in line


def test_fatigue_scene_options_given_override_not_given_keep(inputs):
    """Reference: the scene's [fatigue] keys (stress_factor 7.3125, methods goodman,
    gerber, none, hysteresis 0) unless an option is given."""
    (inputs / "h.csv").write_text("t,s\n0,0\n1,10e6\n2,-5e6\n3,8e6\n4,-2e6\n5,0\n")
    paper = SCENES / "paper_robot.toml"
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--scene", paper, "--json")
    assert rc == 0, err
    a = json.loads(out)
    assert a["stress_factor"] == 7.3125 and a["methods"] == ["goodman", "gerber", "none"]
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--scene", paper, "--scale", "2",
                       "--methods", "none", "--json")
    b = json.loads(out)
    assert b["stress_factor"] == 2.0 and b["methods"] == ["none"]
    assert b["damage"]["none"] < a["damage"]["none"]


def test_fatigue_minimal_call_counts_without_a_correction_and_says_so(inputs):
    (inputs / "h.csv").write_text("t,s\n0,0\n1,100\n2,-50\n3,80\n4,-20\n5,0\n")
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--basquin",
                       "m=5,Sc=100,Nc=1e6,on=range")
    assert rc == 0, err
    assert "none" in out and "give --Su for Goodman and Gerber" in out
    assert "ASTM E1049-85, residue as half cycles" in out         # the counting, stated
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--basquin", "m=5,Sc=100,Nc=1e6",
                       "--methods", "goodman")
    assert rc == 2
    line = one_line_error(err, "--Su")
    assert "fatigue.Su" not in line
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--basquin", "m=5,Sc=100,Nc=1e6",
                       "--methods", "morrow", "--sigma-f", "900", "--json")
    assert rc == 0, err and json.loads(out)["methods"] == ["morrow"]
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--repeating")
    assert rc == 2


def test_fatigue_scene_without_a_curve_is_not_a_silent_placeholder(inputs):
    (inputs / "h.csv").write_text("t,s\n0,0\n1,100\n2,0\n")
    rc, _, err = cli("fatigue", "h.csv", "--column", "s", "--scene",
                     SCENES / "cantilever_gravity.toml", "--methods", "none")
    assert rc == 2
    one_line_error(err, "cantilever_gravity.toml", "no [fatigue] section", "--basquin")


def test_error_estimate_both_is_accepted(inputs):
    rc, out, err = cli("run", "sw.toml", "--json", "--set", "solver.error_estimate=both")
    assert rc == 0, err
    e = json.loads(out)["error_estimate"]
    assert e["method"] == "both" and "time" in e and "mesh" in e


def test_lives_in_hours_and_years(inputs):
    """Reference: hours = repeats x cycle time / 3600, years = hours / hours_per_year."""
    rc, out, err = cli("life", "p.toml", "--quiet", "--set", "fatigue.hours_per_year=2000")
    assert rc == 0, err
    rc, js, _ = cli("life", "p.toml", "--json", "--set", "fatigue.hours_per_year=2000")
    s = json.loads(js)
    crit = s["critical_point"]
    n = s["life_repeats"][crit]["goodman"]
    assert s["cycle_time_s"] == 4.0
    assert s["life_hours"][crit]["goodman"] == pytest.approx(n * 4.0 / 3600)
    assert s["life_years"][crit]["goodman"] == pytest.approx(n * 4.0 / 3600 / 2000)
    assert "2000 h a year" in out and " h = " in out and "years" in out


def test_error_estimate_reports_what_the_scene_is_about(inputs):
    """A tip held by the arm's bracket is not reported (its 0 m is not 'exact'); the life's
    and the drive torque's estimates are."""
    from cable_sim.cli.run import format_estimate
    rc, out, err = cli("life", "p.toml", "--json", "--set", "solver.error_estimate=step_doubling")
    assert rc == 0, err
    e = json.loads(out)["error_estimate"]
    assert e["tip_held"] and "joint_1" in e["reactions_rel"]
    text = format_estimate(e)
    assert "tip" not in text.split("(")[0] and "drive torque" in text
    assert "critical life" in text and "worst point" in text
    rc, out, err = cli("run", "sw.toml", "--json", "--set", "solver.error_estimate=step_doubling")
    e = json.loads(out)["error_estimate"]
    assert not e["tip_held"] and "tip" in format_estimate(e)


def test_study_of_a_scene_without_fatigue_data_defaults_to_peak_strain(inputs, tmp_path):
    (inputs / "g.toml").write_text((SCENES / "cantilever_gravity.toml").read_text()
                                   .replace("elements = 8", "elements = 2"))
    rc, out, err = cli("study", "g.toml", "--levels", "2")
    assert rc == 0, err
    assert "study of peak_strain" in out
    assert "study [" in err                                    # progress, one reporter
    rc, out, err = cli("study", "g.toml", "--levels", "2", "--quantity", "life")
    assert rc == 2
    one_line_error(err, "g.toml", "[fatigue]")
    assert "running" not in err and "study [" not in err       # checked before any rung


@pytest.mark.parametrize("name", ["cantilever_gravity", "cantilever_tip_load"])
def test_life_of_a_static_cantilever_says_why_not_in_one_line(inputs, name):
    rc, _, err = cli("life", SCENES / f"{name}.toml")
    assert rc == 2
    one_line_error(err, f"{name}.toml", "static scene has no load cycles")


@pytest.mark.parametrize("name", ["cantilever_swing", "clamped_release"])
def test_life_of_the_dynamic_cantilevers_works(inputs, name):
    rc, out, err = cli("life", SCENES / f"{name}.toml", "--quiet", "--set", "scene.duration=0.05",
                       "--set", "solver.error_estimate=none")
    assert rc == 0, err
    assert "shortest life" in out


def test_help_version_and_commands(inputs):
    rc, out, _ = cli("--help")
    assert rc == 0
    for c in ("run", "life", "fatigue", "study", "calibrate", "batch", "view"):
        assert re.search(rf"^\s+{c}\s", out, re.M), c
    rc, out, _ = cli("--version")
    assert rc == 0 and out.startswith("cable-sim ")
    rc, out, _ = cli("study", "--help")
    assert "--levels" in out and "(default 3)" in out
    rc, out, _ = cli("run", "--help")
    assert "(default: joint_trajectory)" in out or "default joint_trajectory" in out
    assert "--quiet" in out


def test_readme_commands_table_lists_every_option_family():
    readme = (ROOT / "README.md").read_text()
    table = readme[readme.index("## Commands"):readme.index("## How it works")]
    assert "--levels" in table and "--start" in table
    assert (ROOT / "LICENSE").exists()
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["requires-python"] == ">=3.11,<3.14"
    assert meta["license"] == {"file": "LICENSE"}


def test_paper_scene_header_states_the_files_values():
    """Reference: the file's own [trajectory] and [cable] values."""
    text = (SCENES / "paper_robot.toml").read_text()
    sc = tomllib.loads(text)
    poses = sorted({p[0] for p in sc["trajectory"]["positions"]})
    header = "".join(ln for ln in text.splitlines() if ln.startswith("#"))
    assert "joint_1 = " + ", ".join(f"{p:g}" for p in poses) + " rad" in header
    x0 = sc["cable"]["origin"][0]
    assert f"x = {x0:g} m" in header
    assert f"x = {x0 + sc['cable']['length']:g} m" in header


def test_set_file_paths_resolve_against_the_current_folder(inputs):
    (inputs / "sub").mkdir()
    (inputs / "sub" / "p.toml").write_text((inputs / "p.toml").read_text())
    rc, out, err = cli("run", "sub/p.toml", "--quiet", "--set", "trajectory.csv=t.csv", "--json")
    assert rc == 0, err
    assert json.loads(out)["trajectory"]["source"] == str(inputs / "t.csv")


def test_batch_ranking_shows_the_error_estimate(inputs):
    from cable_sim.batch.results import format_ranking
    entry = {"name": "a", "status": "ok", "labels": {}, "values": {}, "trajectory": None,
             "critical_point": "elem1_top", "critical_life_repeats": {"goodman": 1e6},
             "error_critical_life_rel": 0.03, "error_life_rel": 0.08, "run_id": "abc", "warnings": [], "peak_strain": 0.01}
    res = {"runs": [entry], "ranked_by": "goodman", "ranking": ["a"], "keys": [], "axes": [],
           "grouped_keys": []}
    text = format_ranking(res)
    # beside the critical life, its own estimate (not the worst point's)
    assert "error est." in text and "~3 %" in text and "~8 %" not in text


def test_batch_ranking_notes_name_each_warning():
    """A taut span is not a large strain: each warning's note says what it is."""
    from cable_sim.batch.results import format_ranking
    base = {"status": "ok", "labels": {}, "values": {}, "trajectory": None,
            "critical_point": "p", "critical_life_repeats": {"goodman": 1e6}, "run_id": "r"}
    taut = dict(base, name="a", peak_strain=0.05, warnings=[
        "span start-end is taut: end-to-end distance 1.000 of its length along the cable"])
    big = dict(base, name="b", peak_strain=0.12, warnings=[
        "peak strain 0.12 at p (t = 1 s) is beyond small strain (0.1): indicative"])
    res = {"runs": [taut, big], "ranked_by": "goodman", "ranking": ["a", "b"], "keys": [],
           "axes": [], "grouped_keys": []}
    rows = {line.split()[1]: line for line in format_ranking(res).splitlines()[2:]}
    assert rows["a"].rstrip().endswith("span start-end is taut") and "strain" not in rows["a"]
    assert "strain 0.12: beyond small strain" in rows["b"]


def test_progress_of_companions_and_calibration_in_plain_lines(inputs):
    """One reporter everywhere: the error-estimate companions and the calibration report
    progress; stderr is not a terminal here, so plain lines without carriage returns."""
    rc, _, err = cli("life", "p.toml", "--set", "solver.error_estimate=both")
    assert rc == 0, err
    assert "error estimate (2 dt) [" in err and "error estimate (2x mesh) [" in err
    assert "\r" not in err
    rc, _, err = cli("calibrate", SCENES / "clamped_release.toml",
                     SCENES / "clamped_release_measured.csv", "--max-sims", "2")
    assert rc in (0, 4), err
    assert "calibrate" in err and "[" in err and "\r" not in err
