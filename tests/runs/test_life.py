"""Strain to life: points of interest, stress, the paper scene's Table 3 shape, CLIs."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cable_sim.runs.job import run_job
from cable_sim.scene import SceneError, load_scene
from cable_sim.mechanics.material import Material
from cable_sim.mechanics.strain import counted_quantities, stress_from_strain

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenes" / "paper_robot.toml"
FAST = ["solver.error_estimate=\"none\""]


def test_stress_and_principal_values_of_a_known_strain():
    """Reference: Hooke's law by hand (Voigt, engineering shear) and the eigenvalues of a
    plane stress state sigma_1,2 = (sx + sy)/2 +- sqrt(((sx - sy)/2)^2 + txy^2)."""
    E, G = 2e9, 0.8e9
    nu = E / (2 * G) - 1
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    eps = np.zeros((3, 3))
    eps[0, 0], eps[0, 1] = 1e-3, 2e-4
    eps[1, 0] = eps[0, 1]
    S = stress_from_strain(eps, Material(E, G, 1.0))
    assert S[0, 0] == pytest.approx((lam + 2 * G) * 1e-3)
    assert S[1, 1] == pytest.approx(lam * 1e-3)
    assert S[0, 1] == pytest.approx(G * 4e-4)          # G * gamma_12, gamma = 2 eps
    q = counted_quantities(eps, S)
    sx, sy, t = S[0, 0], S[1, 1], S[0, 1]
    s1 = (sx + sy) / 2 + np.hypot((sx - sy) / 2, t)
    assert q["max_principal"] == pytest.approx(max(s1, S[2, 2]))
    assert q["abs_max_principal"] == pytest.approx(s1)
    assert q["axial_strain"] == 1e-3 and q["axial_stress"] == S[0, 0]
    vm = np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - S[2, 2]) ** 2 + (S[2, 2] - sx) ** 2) + 3 * t * t)
    assert q["signed_von_mises"] == pytest.approx(vm)


def test_compressive_principal_stress_keeps_its_sign():
    """The default counted quantity is signed: a compressed fibre counts negative."""
    eps = np.diag([-1e-3, 0.0, 0.0])
    S = stress_from_strain(eps, Material(1e9, 0.5e9, 1.0))
    q = counted_quantities(eps, S)
    assert q["abs_max_principal"] == pytest.approx(-1e6)
    assert q["signed_von_mises"] == pytest.approx(-1e6)


@pytest.fixture(scope="module")
def paper_life():
    return run_job(load_scene(PAPER, FAST), life=True)


def test_paper_scene_has_the_papers_table3_shape(paper_life):
    """Reference: Yoon, Park & Yim (2008) Table 3: of its six points, the top of the first
    element, next to the base, has the shortest life, and the cable's critical point is on
    the top of the paper's first element (its first 0.1 m); Goodman is shorter than no
    correction where the mean stress is tensile (and equal where it is compressive:
    compressive means are clipped)."""
    s = paper_life.summary
    life = s["life_repeats"]
    table3 = [f"elem{e}_{side}" for e in (1, 2, 3) for side in ("top", "bottom")]
    assert min(table3, key=lambda p: life[p]["goodman"]) == "elem1_top"
    pts = {p["name"]: p for p in s["points"]}
    crit = s["critical_point"]
    assert crit.endswith("_top") and pts[crit]["s"] <= 0.1
    assert all(life[crit]["goodman"] <= life[p]["goodman"] for p in life)
    assert pts["elem1_top"]["element"] == 1 and pts["elem1_top"]["xi"] == 0.0
    assert pts["elem1_top"]["max"] > 0        # tensile at the top next to the base
    assert life["elem1_top"]["goodman"] < life["elem1_top"]["none"]
    assert life["elem1_top"]["gerber"] < life["elem1_top"]["none"]
    assert life["elem1_top"]["goodman"] < life["elem1_top"]["gerber"]
    for p, lp in life.items():
        d = s["damage_per_repeat"][p]["none"]
        assert lp["none"] == pytest.approx(1 / d) if d > 0 else lp["none"] == float("inf")
    assert s["cycle_time_s"] == pytest.approx(4.0)


def test_life_does_not_depend_on_the_repeat_count(paper_life):
    """The last repeat is counted closed: three repeats give the life of two (the start-up
    transient is damped out after one cycle)."""
    three = run_job(load_scene(PAPER, FAST + ["trajectory.repeat=3"]), life=True)
    a = paper_life.summary["life_repeats"]["elem1_top"]["goodman"]
    b = three.summary["life_repeats"]["elem1_top"]["goodman"]
    assert b == pytest.approx(a, rel=1e-3)


def test_scene_points_are_validated(tmp_path):
    """A point beyond the cable's end, or with both an angle and offsets, is a SceneError
    naming the point, at load."""
    with pytest.raises(SceneError, match=r"points\[0\]\.s = 0.5 m is beyond the end"):
        load_scene(PAPER, ["points=[{name='p', s=0.5}]"])
    with pytest.raises(SceneError, match=r"points\[0\] \(p\): give angle or y and z"):
        load_scene(PAPER, ["points=[{name='p', s=0.1, angle=1.0, y=0.0}]"])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "cable_sim.cli", *args], capture_output=True,
                          text=True, cwd=ROOT)


def test_cli_life_table_json_and_history_columns(tmp_path):
    """`cable-sim life` prints the Table 3 layout; --json has the documented keys; --out
    writes history.csv with <quantity>:<point> columns."""
    out = tmp_path / "o"
    r = _cli("life", str(PAPER), "--set", "trajectory.repeat=1", "--set", "solver.dt=2e-3",
             "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for key in ("points", "life_repeats", "damage_per_repeat", "critical_point", "cycle_time_s",
                "run_time_s", "error_estimate"):
        assert key in s
    assert set(s["life_repeats"]["elem1_top"]) == {"goodman", "gerber", "none"}
    assert {"name", "element", "xi", "y", "z", "max", "min"} <= set(s["points"][0])
    assert "life_rel" in s["error_estimate"]
    head = next(csv.reader((out / "history.csv").open()))
    assert "abs_max_principal:elem1_top" in head and "axial_strain:elem3_bottom" in head
    assert (out / "frames.npz").exists()
    t = _cli("life", str(PAPER), "--set", "trajectory.repeat=1", "--set", "solver.dt=2e-3")
    assert t.returncode == 0
    crit = s["critical_point"]
    assert "goodman" in t.stdout and f"{crit} *" in t.stdout and "shortest life" in t.stdout


def test_cli_fatigue_on_a_measured_history(tmp_path):
    """`cable-sim fatigue`: constant-amplitude history, damage = n / N(S) (Basquin, no
    mean stress: N = Nc (Sa / Sc)^-m)."""
    t = np.linspace(0, 10, 401)
    y = 50e6 * np.sin(2 * np.pi * t)         # 10 full cycles of amplitude 50 MPa
    p = tmp_path / "gauge.csv"
    np.savetxt(p, np.column_stack([t, y]), delimiter=",", header="t,stress", comments="")
    r = _cli("fatigue", str(p), "--column", "stress", "--basquin", "m=5,Sc=100e6,Nc=1e6",
             "--methods", "none", "--json", "--repeating")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["counted_closed"]
    N = 1e6 * (50e6 / 100e6) ** -5
    assert out["damage"]["none"] == pytest.approx(10 / N, rel=1e-3)
    assert out["life_repeats"]["none"] == pytest.approx(N / 10, rel=1e-3)
    rng = np.array(out["cycles"])[:, 0]
    assert np.max(rng) == pytest.approx(100e6, rel=1e-3)
    # by default the record is counted as measured (ASTM E1049-85: the residue as half
    # cycles), which the rainflow tests check against the standard and the rainflow package
    from cable_sim.fatigue import BasquinCurve, count_cycles, miner_damage
    rec = _cli("fatigue", str(p), "--column", "stress", "--basquin", "m=5,Sc=100e6,Nc=1e6",
               "--json")
    out = json.loads(rec.stdout)
    assert not out["counted_closed"] and out["methods"] == ["none"]
    assert out["damage"]["none"] == pytest.approx(
        miner_damage(count_cycles(y), BasquinCurve(5, 100e6, 1e6)), rel=1e-12)
    bad = _cli("fatigue", str(p), "--column", "strain", "--basquin", "m=5,Sc=1,Nc=1")
    assert bad.returncode == 2 and "no column 'strain'" in bad.stderr


def test_life_from_a_trajectory_bag_equals_the_scenes_own_trajectory(tmp_path):
    """`cable-sim life --trajectory BAG --topic NAME`: the paper cycle written as a
    JointTrajectory bag (the scene's waypoints, quintic rest-to-rest) gives the same life
    as the scene's inline trajectory."""
    from ros_node.bag import write_trajectory_bag
    scene = load_scene(PAPER)
    tr = scene.trajectory
    bag = tmp_path / "cycle"
    write_trajectory_bag(bag, np.array(tr.times), tr.joints, np.array(tr.positions),
                         np.zeros_like(np.array(tr.positions)), kind="joint_trajectory")
    common = ["--set", "trajectory.repeat=1", "--set", "solver.dt=2e-3", "--set",
              "solver.error_estimate=\"none\"", "--json"]
    a = json.loads(_cli("life", str(PAPER), *common).stdout)
    r = _cli("life", str(PAPER), *common, "--trajectory", str(bag), "--topic", "joint_trajectory")
    assert r.returncode == 0, r.stderr
    b = json.loads(r.stdout)
    assert b["life_repeats"]["elem1_top"]["goodman"] == pytest.approx(
        a["life_repeats"]["elem1_top"]["goodman"], rel=1e-9)
    bad = _cli("life", str(PAPER), "--trajectory", str(bag), "--topic", "nope")
    assert bad.returncode == 2 and "nope" in bad.stderr
