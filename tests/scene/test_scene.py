"""Scene validation and the `cable-sim run` command, through the installed entry point."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cable_sim.scene import SceneError, load_scene

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"
CLI = [sys.executable, "-m", "cable_sim.cli"]


def cli(*args):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=ROOT)


@pytest.mark.parametrize("text, needle", [
    ("[scene]\nkind='static'\n[cable]\nlength=0.3\n", "missing key cable.elements"),
    ("[scene]\nkind='static'\nbogus=1\n", "unknown key scene.bogus"),
    ("[scen]\nkind='static'\n", "unknown section [scen]"),
    ("[scene]\nkind='static'\n[cable]\nlength='long'\n", "cable.length must be a number"),
    ("[scene]\nkind='sometimes'\n", "scene.kind must be one of static, dynamic"),
    ("[scene]\nkind = \n", "not valid TOML"),
])
def test_bad_scene_files_name_the_key_and_file(tmp_path, text, needle):
    """Malformed scenes are SceneErrors naming the file and the key."""
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    assert needle in str(exc.value) and str(p) in str(exc.value)


def test_set_overrides_parse_toml_values():
    """--set values are TOML: lists, floats, strings."""
    sc = load_scene(SCENES / "cantilever_gravity.toml",
                    ["scene.gravity=[0,0,0]", "cable.elements=4", "clamp.mode=position"])
    assert sc.scene.gravity == (0.0, 0.0, 0.0)
    assert sc.cable.elements == 4 and sc.clamp.mode == "position"


def test_cli_bad_key_exits_2_without_traceback():
    """A bad --set is exit status 2 with a one-line error naming the key, no traceback."""
    r = cli("run", str(SCENES / "cantilever_gravity.toml"), "--set", "cable.elemnts=4")
    assert r.returncode == 2
    assert "cable.elemnts" in r.stderr and "Traceback" not in r.stderr


def test_cli_run_json_and_out(tmp_path):
    """--json prints the documented keys; --out writes the same summary and the history."""
    out = tmp_path / "o"
    r = cli("run", str(SCENES / "cantilever_swing.toml"), "--set", "scene.duration=0.05",
            "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for key in ("scene", "kind", "run_time_s", "simulated_time_s", "steps", "newton_iterations",
                "tip_position_m", "max_constraint_violation", "error_estimate"):
        assert key in s
    assert s["kind"] == "dynamic" and s["steps"] == 50
    assert s["simulated_time_s"] == pytest.approx(0.05)
    assert s["error_estimate"]["method"] == "both"      # 3 elements: too few to halve
    assert {"time", "mesh"} <= set(s["error_estimate"])
    assert len(s["error_estimate"]["tip_position_m"]) == 3
    assert json.loads((out / "summary.json").read_text())["steps"] == 50
    rows = list(csv.reader((out / "history.csv").open()))
    assert rows[0][:4] == ["t", "tip_x", "tip_y", "tip_z"]
    assert "abs_max_principal:s0mm_top" in rows[0]
    assert len(rows) == 1 + 51
    assert [float(x) for x in rows[-1][1:4]] == pytest.approx(s["tip_position_m"], abs=1e-9)


def test_cli_static_summary_is_readable():
    """Without --json, a readable summary with the error estimate beside the run time."""
    r = cli("run", str(SCENES / "cantilever_tip_load.toml"))
    assert r.returncode == 0, r.stderr
    assert "run time" in r.stdout and "error estimate" in r.stdout and "coarse" in r.stdout


def test_installed_entry_point_runs():
    """The console script from pyproject works (what a user types)."""
    exe = shutil.which("cable-sim", path=str(Path(sys.executable).parent))
    assert exe, "cable-sim console script not installed in this environment"
    r = subprocess.run([exe, "run", str(SCENES / "cantilever_gravity.toml"), "--json"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    tip = json.loads(r.stdout)["tip_position_m"]
    assert tip[2] < 0
