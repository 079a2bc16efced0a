"""Small, fast inputs for the command-line tests: the paper scene cut to 0.05 s (50 steps)
and the swinging cantilever cut to 0.05 s, without error-estimate companions, a URDF of
the paper's arm, and a recorded bag of the paper's motion."""

import contextlib
import io
import re
from pathlib import Path

import pytest

from cable_sim.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

URDF = """<robot name="paper">
  <link name="base"/>
  <link name="arm"><inertial><mass value="10"/><origin xyz="0.3 0 0"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
  <joint name="joint_1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit velocity="3"/></joint>
</robot>
"""


def short_paper(text):
    """The paper scene's text cut to 0.05 s of its first move, no companions."""
    text = text.replace('kind = "dynamic"\n', 'kind = "dynamic"\nduration = 0.05\n', 1)
    text = text.replace("repeat = 2", "repeat = 1")
    return text.replace("rho_inf = 0.8", 'rho_inf = 0.8\nerror_estimate = "none"')


def urdf_scene(text, urdf="robot.urdf"):
    """A scene text with the inline links replaced by a URDF file."""
    text = re.sub(r"\[\[links\]\].*?(?=\[trajectory\])", "", text, flags=re.S)
    return text.replace('mode = "auto"', f'mode = "auto"\nurdf = "{urdf}"')


@pytest.fixture
def inputs(tmp_path, monkeypatch):
    """A folder (the current folder) with p.toml (paper, 0.05 s), sw.toml (swing, 0.05 s),
    pu.toml (paper with robot.urdf), robot.urdf and t.csv (a 3-sample trajectory)."""
    paper = short_paper((SCENES / "paper_robot.toml").read_text())
    (tmp_path / "p.toml").write_text(paper)
    sw = (SCENES / "cantilever_swing.toml").read_text().replace("duration = 2.0", "duration = 0.05")
    (tmp_path / "sw.toml").write_text(sw.replace("rho_inf = 0.8",
                                                 'rho_inf = 0.8\nerror_estimate = "none"'))
    (tmp_path / "robot.urdf").write_text(URDF)
    (tmp_path / "pu.toml").write_text(urdf_scene(paper))
    (tmp_path / "t.csv").write_text("t,joint_1\n0,0\n0.025,0.001\n0.05,0.002\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def cli(*argv):
    """``cable-sim ARGV`` in this process: (exit status, stdout, stderr).  An exception
    that escapes ``main`` is a traceback for the user, and fails the test here."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:     # argparse's usage errors
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def one_line_error(err, *needles):
    """stderr is one ``cable-sim: error:`` line holding every needle."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("cable-sim: error: "), err
    for n in needles:
        assert n in lines[0], (n, err)
    return lines[0]
