"""``solver.kernels``: "auto" picks by the run's work, and a numpy run never loads numba."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cable_sim.runs.build import build, with_kernels
from cable_sim.runs.kernel_choice import (ELEMENT_SAVING_S, INSTALL_STEPS, LOAD_S,
                                          STEP_SAVING_S, choose_kernels, run_steps)
from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene, variant

ROOT = Path(__file__).resolve().parents[2]
SWING = ROOT / "scenes" / "cantilever_swing.toml"
PAPER = ROOT / "scenes" / "paper_robot.toml"
TIP = ROOT / "scenes" / "cantilever_tip_load.toml"
RELEASE = ROOT / "scenes" / "clamped_release.toml"
NONE = 'solver.error_estimate="none"'


def test_job_import_and_a_numpy_run_do_not_import_numba():
    """Reference: ``sys.modules`` of a fresh interpreter: importing the job and the command
    line, then a short numpy run with its life (rainflow counting of a short history), leave
    numba unimported (its import and start-up cost about a second)."""
    code = (
        "import sys\n"
        "import cable_sim.runs.job, cable_sim.cli\n"
        "assert 'numba' not in sys.modules, 'imported by cable_sim.runs.job or cable_sim.cli'\n"
        "from cable_sim.runs.job import run_job\n"
        "from cable_sim.scene import load_scene\n"
        f"sc = load_scene({str(SWING)!r}, ['scene.duration=0.005', 'solver.kernels=\"numpy\"',\n"
        "                                 'solver.error_estimate=\"none\"'])\n"
        "job = run_job(sc, life=True)\n"
        "assert job.summary['solver']['kernels'] == 'numpy', job.summary['solver']\n"
        "assert job.summary['steps'] == 5\n"
        "assert 'numba' not in sys.modules, 'imported by a numpy run'\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    proc = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("path, overrides, kernels", [
    (SWING, ["scene.duration=0.01"], "numpy"),           # 50 steps: the load is not repaid
    (SWING, [], "numba"),                                # 2 s: 2040 steps
    (PAPER, ["scene.duration=0.01"], "numpy"),
    (PAPER, [], "numba"),                                # the trajectory: 4 s x 2 repeats
    (TIP, ["cable.elements=500", NONE], "numpy"),        # static: the installed state only
    (RELEASE, [], "numpy"),                              # 640 steps on 4 elements
])
def test_auto_picks_numba_for_long_runs_and_numpy_for_short_ones(path, overrides, kernels):
    """Reference: the rule of ``cable_sim.runs.kernel_choice``, steps * (0.5 ms + 10 us x
    elements) > 0.42 s, evaluated by hand for each case (clamped_release: 640 steps x
    0.54 ms = 0.35 s); the built run uses what it says."""
    scene = load_scene(path, overrides)
    assert scene.solver.kernels == "auto"                # the default
    sim = build(scene)
    assert choose_kernels(scene, sim.trajectory) == kernels
    assert sim.cable.element.kernels == kernels
    assert sim.stepper.compiled == (kernels == "numba")


def test_run_length_of_the_rule():
    """Reference: duration / dt plus the installed state's ``INSTALL_STEPS``; a robot scene
    without a duration runs its trajectory's repeats (4 s x 2 at dt = 1 ms); a live
    trajectory has no end; the break-even of a 3-element mesh is 0.42 s / 0.53 ms."""
    assert run_steps(load_scene(SWING)) == pytest.approx(INSTALL_STEPS + 2000)
    paper = load_scene(PAPER)
    assert run_steps(paper, build(paper).trajectory) == pytest.approx(INSTALL_STEPS + 8000)
    assert run_steps(paper, object()) == float("inf")
    assert run_steps(load_scene(TIP)) == INSTALL_STEPS
    steps = LOAD_S / (STEP_SAVING_S + 3 * ELEMENT_SAVING_S)         # about 790
    short = load_scene(SWING, [f"scene.duration={(steps - INSTALL_STEPS - 5) * 1e-3}", NONE])
    long = load_scene(SWING, [f"scene.duration={(steps - INSTALL_STEPS + 5) * 1e-3}", NONE])
    assert (choose_kernels(short), choose_kernels(long)) == ("numpy", "numba")
    assert choose_kernels(short, repeats=2) == "numba"          # calibration, studies


def test_a_study_or_calibration_chooses_once_for_all_its_runs():
    """Reference: ``with_kernels`` resolves "auto" for ``repeats`` runs of the scene's cost
    (clamped_release: 0.35 s a run, so 2 runs repay the load) and its variants keep the
    choice; a robot scene without a duration is resolved from its trajectory; the rung runs
    what its scene says."""
    release = load_scene(RELEASE)
    assert with_kernels(release).solver.kernels == "numpy"
    study = with_kernels(release, repeats=2)
    assert study.solver.kernels == "numba"
    rung = variant(study, {"solver.dt": 5e-4, "scene.duration": 0.003, "cable.elements": 2})
    assert rung.solver.kernels == "numba" and choose_kernels(rung) == "numba"
    summary, _, _ = simulate(variant(rung, {"solver.error_estimate": "none"}))
    assert summary["solver"]["kernels"] == "numba"
    assert with_kernels(load_scene(PAPER)).solver.kernels == "numba"      # 8040 steps


@pytest.mark.parametrize("kernels", ["numba", "numpy"])
def test_an_explicit_choice_is_kept(kernels):
    """Reference: the scene's own setting, whatever the run's length."""
    scene = load_scene(SWING, [f'solver.kernels="{kernels}"', "scene.duration=0.01"])
    assert choose_kernels(scene) == kernels
    assert build(scene).cable.element.kernels == kernels
