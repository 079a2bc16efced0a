"""Property-based fuzzing of the command line's bad-input promise (issue 17).

Generated scenes (text mutations), ``--set`` values, trajectory CSVs, URDFs and bags are
run through ``cable-sim`` in this process; whatever they are, the outcome must be one the
README promises:

* exit 0 with finite outputs (the JSON summary has no NaN; infinite lives are "inf"),
* exit 2 with one line ``cable-sim: error: ...`` naming the file (or the ``--set`` /
  option) at fault,
* exit 3 (the solver cannot go on), one line,

never a traceback (an exception escaping ``main``), never more than 60 s.

``make test`` runs a fixed-seed, bounded set (``HYPOTHESIS_PROFILE=ci``, the default:
derandomized, 30 examples per target); ``make fuzz`` runs the long, random one
(``HYPOTHESIS_PROFILE=fuzz``: 400 examples per target, new seeds each time).
"""

import json
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cable_sim.scene.schema import keys_of
from cable_sim.scene.sections import SECTIONS
from tests.cli.conftest import SCENES, URDF, cli, short_paper, urdf_scene

settings.register_profile("ci", max_examples=30, derandomize=True, deadline=60_000,
                          database=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fuzz", max_examples=400, deadline=60_000, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

PAPER = short_paper((SCENES / "paper_robot.toml").read_text())
SWING = (SCENES / "cantilever_swing.toml").read_text().replace(
    "duration = 2.0", "duration = 0.05").replace("rho_inf = 0.8",
                                                 'rho_inf = 0.8\nerror_estimate = "none"')

#: Every single-table scene key, "section.key".
KEYS = sorted(f"{sec}.{k}" for sec, (_, cls, many) in SECTIONS.items() if not many
              for k in keys_of(cls))

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e-9, 1e9, 0.5, -1.0, 2.0]),
    st.integers(min_value=-10**20, max_value=10**20))


def toml_value(v):
    """A Python value as TOML text (nan and inf spelled as TOML spells them)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


VALUES = st.recursive(
    st.one_of(NUMBERS, st.booleans(), st.text(max_size=8),
              st.sampled_from(["quintic", "cubic", "auto", "static", "dynamic", "sparse",
                               "ground", "arm", "base", "none", "both", "goodman"])),
    lambda inner: st.lists(inner, max_size=4), max_leaves=8)


def check_outcome(rc, out, err, names):
    """The README's promise for one command (see the module docstring)."""
    assert rc in (0, 2, 3), (rc, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert not any("Traceback" in ln for ln in lines), err
    if rc == 0:
        _assert_finite(json.loads(out))
        return
    problems = [ln for ln in lines if ln.startswith("cable-sim: error:")
                or ln.startswith("cable-sim: solver failed:")]
    assert len(problems) == 1 and problems[0] == lines[-1], err
    if rc == 2:
        assert any(n in problems[0] for n in names), (names, err)


def _assert_finite(obj, where="summary"):
    if isinstance(obj, dict):
        for k, v in obj.items():
            _assert_finite(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _assert_finite(v, f"{where}[{i}]")
    elif isinstance(obj, float):
        assert math.isfinite(obj), where
    elif obj is None:
        assert where.endswith((".error", ".error_type", ".run_time_s")), where


def _run(folder, scene_text, *extra, scene="s.toml", command="life"):
    (folder / scene).write_text(scene_text)
    return cli(command, folder / scene, "--json", *extra)


@given(key=st.sampled_from(KEYS), value=VALUES)
def test_fuzz_set_values(key, value):
    with tempfile.TemporaryDirectory() as tmp:
        rc, out, err = _run(Path(tmp), PAPER, "--set", f"{key}={toml_value(value)}")
    check_outcome(rc, out, err, ["s.toml", "--set", key])


@given(data=st.data())
def test_fuzz_scene_text(data):
    """A scene file with a line deleted, duplicated or replaced by a random one, or a value
    of a random line replaced."""
    lines = data.draw(st.sampled_from([PAPER, SWING])).splitlines()
    i = data.draw(st.integers(0, len(lines) - 1))
    how = data.draw(st.sampled_from(["delete", "duplicate", "value", "text", "bytes"]))
    if how == "delete":
        del lines[i]
    elif how == "duplicate":
        lines.insert(i, lines[i])
    elif how == "value" and "=" in lines[i]:
        lines[i] = lines[i].split("=")[0] + "= " + toml_value(data.draw(VALUES))
    else:
        lines[i] = data.draw(st.text(max_size=30))
    text = "\n".join(lines) + "\n"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if how == "bytes":
            raw = bytearray(text.encode())
            for _ in range(data.draw(st.integers(1, 5))):
                raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
            (folder / "s.toml").write_bytes(bytes(raw))
            rc, out, err = cli("life", folder / "s.toml", "--json")
        else:
            rc, out, err = _run(folder, text)
    check_outcome(rc, out, err, ["s.toml"])


def _dress_text():
    """The KR16 dress pack cut to 0.01 s on 4 elements, no companion; its robot folder is
    linked beside the mutated copy."""
    text = (SCENES / "kr16_dresspack.toml").read_text()
    return text.replace('kind = "dynamic"\n', 'kind = "dynamic"\nduration = 0.01\n', 1)


DRESS = _dress_text()
#: The lines of the route and its checks ([[clips]], [[springs]], [contact], [[shapes]],
#: [mount], [checks]): where the dress-pack keys are.
DRESS_LINES = [i for i, ln in enumerate(DRESS.splitlines())
               if "=" in ln and not ln.lstrip().startswith("#")]


@settings(max_examples=12)
@given(data=st.data())
def test_fuzz_dress_pack_scene(data):
    """The dress-pack scene with a line deleted, duplicated or a value replaced: clips,
    guides, springs, contact shapes and checks keep the promise too."""
    lines = DRESS.splitlines()
    i = data.draw(st.sampled_from(DRESS_LINES))
    how = data.draw(st.sampled_from(["delete", "duplicate", "value"]))
    if how == "delete":
        del lines[i]
    elif how == "duplicate":
        lines.insert(i, lines[i])
    else:
        lines[i] = lines[i].split("=")[0] + "= " + toml_value(data.draw(VALUES))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "robots").symlink_to(SCENES / "robots")
        rc, out, err = _run(folder, "\n".join(lines) + "\n", "--set", "cable.elements=4")
    check_outcome(rc, out, err, ["s.toml"])


CELLS = st.one_of(NUMBERS.map(toml_value), st.text(max_size=6), st.just(""))


@given(header=st.sampled_from(["t,joint_1", "t", "joint_1,t", "t,joint_1,joint_1", "t,x",
                               "t,joint_1,extra", "", "# c\nt,joint_1"]),
       rows=st.lists(st.one_of(
           st.lists(CELLS, min_size=0, max_size=3).map(",".join),
           st.tuples(st.floats(0, 0.06), st.floats(-0.1, 0.1)).map(
               lambda r: f"{r[0]!r},{r[1]!r}")), max_size=8),
       blank_first=st.booleans())
def test_fuzz_trajectory_csv(header, rows, blank_first):
    text = ("\n" if blank_first else "") + header + "\n" + "\n".join(rows) + "\n"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "traj.csv").write_text(text)
        rc, out, err = _run(folder, PAPER, "--set", f"trajectory.csv={folder / 'traj.csv'}")
    check_outcome(rc, out, err, ["traj.csv", "s.toml"])


URDF_ATTRS = [m.group(0) for m in re.finditer(r'\w+="[^"]*"', URDF)]
URDF_TAGS = ["<child", "<parent", "<mass", "<inertia ", "<origin", "<axis", "<limit",
             "<inertial>", "<joint "]


@given(data=st.data())
def test_fuzz_urdf(data):
    text = URDF
    for _ in range(data.draw(st.integers(1, 3))):
        how = data.draw(st.sampled_from(["attr", "drop", "cut", "noise"]))
        if how == "attr":
            a = data.draw(st.sampled_from(URDF_ATTRS))
            name = a.split("=")[0]
            v = data.draw(st.one_of(st.text(max_size=8), NUMBERS.map(toml_value),
                                    st.lists(NUMBERS.map(toml_value), max_size=4).map(" ".join)))
            text = text.replace(a, f'{name}="{v.replace(chr(34), "")}"', 1)
        elif how == "drop":
            tag = data.draw(st.sampled_from(URDF_TAGS))
            text = re.sub(re.escape(tag) + r"[^>]*/?>", "", text, count=1)
        elif how == "cut":
            text = text[: data.draw(st.integers(0, len(text)))]
        else:
            i = data.draw(st.integers(0, len(text)))
            text = text[:i] + data.draw(st.text(max_size=5)) + text[i:]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "robot.urdf").write_text(text)
        rc, out, err = _run(folder, urdf_scene(PAPER))
    check_outcome(rc, out, err, ["robot.urdf", "s.toml"])


_BAG = {}


def _bag_bytes():
    """A recorded /joint_states bag of the paper's first 0.05 s at 100 Hz (made once)."""
    if not _BAG:
        from ros_node.bag import write_trajectory_bag
        with tempfile.TemporaryDirectory() as tmp:
            t = 1.0 + np.arange(6) / 100
            bag = write_trajectory_bag(Path(tmp) / "run0", t, ["joint_1"],
                                       [[0.01 * (x - 1)] for x in t], kind="joint_states")
            _BAG.update({p.name: p.read_bytes() for p in Path(bag).iterdir()})
    return _BAG


@given(data=st.data())
def test_fuzz_bag(data):
    files = dict(_bag_bytes())
    name = data.draw(st.sampled_from(sorted(files)))
    raw = bytearray(files[name])
    how = data.draw(st.sampled_from(["flip", "zero", "truncate", "replace", "drop"]))
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 20))):
            raw[data.draw(st.integers(0, len(raw) - 1))] ^= data.draw(st.integers(1, 255))
    elif how == "zero":
        a = data.draw(st.integers(0, len(raw) - 1))
        raw[a: a + data.draw(st.integers(1, 4096))] = b"\0" * len(raw[a: a + 4096])
        raw = raw[: len(files[name])]
    elif how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    elif how == "replace":
        raw = bytearray(data.draw(st.one_of(st.binary(max_size=64),
                                            st.text(max_size=64).map(str.encode))))
    files[name] = bytes(raw)
    if how == "drop":
        del files[name]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "run0").mkdir()
        for n, b in files.items():
            (folder / "run0" / n).write_bytes(b)
        rc, out, err = _run(folder, PAPER, "--trajectory", folder / "run0", "--topic",
                            "/joint_states")
    check_outcome(rc, out, err, ["run0"])


@pytest.mark.parametrize("rc, err, ok", [
    (2, "cable-sim: error: s.toml: bad\n", True),
    (2, "Traceback (most recent call last):\n", False),
    (1, "cable-sim: error: s.toml: bad\n", False),
    (2, "cable-sim: error: no file named\n", False),
])
def test_the_fuzz_check_can_fail(rc, err, ok):
    """The property itself: a traceback, an exit 1 or a message naming no file fail it."""
    try:
        check_outcome(rc, "", err, ["s.toml"])
        assert ok
    except AssertionError:
        assert not ok
