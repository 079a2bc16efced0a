"""The README's commands, copied as printed, work after its set-up (issue 18).

Every ``cable-sim`` command of the README (fenced shell blocks and inline code spans,
placeholders like SCENE or [--set ...] excepted) and its ``python -c`` snippet run in a
copy of ``scenes/`` with ``.venv/bin`` on ``PATH`` (what ``. .venv/bin/activate`` does),
in README order, shortened where they are long: the paper scene's motion is cut to 0.2 s,
the KR16 dress pack's to 0.3 s, the study to 2 levels, the calibration to 3 simulations
(then "did not converge", exit 4, is accepted), the batch manifest's runs to 0.1 s.
Commands that need a ROS graph, a display or a Dask cluster are listed in ``NOT_HERE`` with
the test that covers them; a new README command that is neither run nor listed fails this
test.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent

#: Commands this test cannot run here, and where they are covered.
NOT_HERE = {
    "make demo": "the README's first command; CI runs make test, which sets up the same",
    "make test": "this suite",
    ". .venv/bin/activate": "done here by putting .venv/bin on PATH",
    "cable-sim-node": "tests/ros_node/test_node_e2e.py",
    "cable-sim-play": "tests/ros_node/test_play.py",
    ".venv/bin/rerun": "a viewer; tests/viz/test_web_viewer.py",
    "dask": "a cluster; tests/batch/test_batch.py::test_dask_local_cluster_equals_local_pool",
    "OPENBLAS_NUM_THREADS=1 dask": "a cluster; as above",
    "cable-sim batch sweep.toml --scheduler tcp://HOST:8786": "a cluster; as above",
}

SHORT_PAPER = ["--set", "scene.duration=0.2", "--set", "trajectory.repeat=1",
               "--set", "solver.error_estimate=none"]


def readme_commands():
    """(kind, text) of every command in the README, in order."""
    text = (ROOT / "README.md").read_text()
    out = []
    pos = 0
    for m in re.finditer(r"```(\w*)\n(.*?)```", text, re.S):
        out += _inline(text[pos:m.start()])
        pos = m.end()
        lang, body = m.group(1), m.group(2)
        if lang not in ("sh", "bash", "console"):
            continue
        lines = body.splitlines()
        i = 0
        while i < len(lines):
            line = lines[i].strip()
            i += 1
            if lang == "console":
                if not line.startswith("$ "):
                    continue
                line = line[2:]
            if not line or line.startswith("#"):
                continue
            if line.startswith('python -c "'):
                block = [line]
                while "\n".join(block).count('"') % 2:
                    block.append(lines[i])
                    i += 1
                out.append(("python", "\n".join(block)))
                continue
            out.append(("sh", line.split("  #")[0].strip()))
    out += _inline(text[pos:])
    return out


def _inline(prose):
    found = []
    for m in re.finditer(r"`(cable-sim [^`]+)`", prose.replace("\n", " ")):
        cmd = m.group(1)
        if re.search(r"[\[\]]|\b[A-Z][A-Z_.]+\b|\.\.\.", cmd) or len(cmd.split()) < 3 \
                or cmd.split()[2].startswith("-"):
            continue                      # a synopsis with placeholders, or a mention
        found.append(("sh", " ".join(cmd.split())))
    return found


def _shorten(argv, folder):
    cmd = argv[1] if len(argv) > 1 else ""
    if argv[0] != "cable-sim":
        return argv, (0,)
    if cmd in ("run", "life", "study") and "paper_robot" in argv[2]:
        argv = argv + SHORT_PAPER
    if cmd in ("run", "life") and "kr16_dresspack" in argv[2]:
        argv = argv + ["--set", "scene.duration=0.3"]      # the cycle is 6 s, 60 s to solve
    if cmd == "study":
        argv = [a if not re.fullmatch(r"\d+", a) or argv[argv.index(a) - 1] != "--levels"
                else "2" for a in argv]
    if cmd == "table3":                   # no converged companion; a fit of 2 simulations
        argv = argv + ["--converged", "0"]
        if "--starts" in argv:            # and 2 random starts
            argv[argv.index("--starts") + 1] = "2"
        return (argv + ["--max-sims", "2"], (0, 4)) if "--fit" in argv else (argv, (0,))
    if cmd == "calibrate":
        return argv + ["--max-sims", "3"], (0, 4)
    if cmd == "batch":
        m = folder / argv[2]
        m.write_text(m.read_text().replace(
            "trajectory.repeat = 2",
            'trajectory.repeat = 1\nscene.duration = 0.1\nsolver.error_estimate = "none"'))
    return argv, (0,)


def _not_here(line):
    return next((k for k in NOT_HERE if line == k or line.startswith(k + " ")), None)


def test_readme_has_commands():
    cmds = [c for _, c in readme_commands()]
    assert any(c.startswith("cable-sim life") for c in cmds)
    assert any(c.startswith("cable-sim batch") for c in cmds)
    assert not _not_here("cable-sim life scenes/paper_robot.toml")


def test_readme_commands_work_as_printed(tmp_path):
    shutil.copytree(ROOT / "scenes", tmp_path / "scenes")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
           "PYTHONPATH": str(ROOT)}

    def sh(argv, ok=(0,)):
        r = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode in ok, (argv, r.returncode, r.stderr[-2000:])
        assert "Traceback" not in r.stderr, (argv, r.stderr[-2000:])
        return r

    # what the README's view examples read: a run folder and a bag
    sh(["cable-sim", "life", "scenes/cantilever_swing.toml", "--out", "out", "--quiet",
        "--set", "scene.duration=0.1", "--set", "solver.error_estimate=none"])
    ran = []
    for kind, line in readme_commands():
        if _not_here(line):
            continue
        if kind == "python":
            sh(["python", "-c", line[len('python -c "'):-1]])
        else:
            argv, ok = _shorten(shlex.split(line), tmp_path)
            if argv[:2] == ["cable-sim", "view"] and argv[2].rstrip("/") == "bag1":
                shutil.copytree(tmp_path / "run0", tmp_path / "bag1", dirs_exist_ok=True)
            sh(argv, ok)
        ran.append(line)
    assert any(r.startswith("cable-sim life scenes/paper_robot.toml --trajectory run0")
               for r in ran)
    assert len(ran) >= 8, ran
