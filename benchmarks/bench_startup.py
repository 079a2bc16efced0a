"""Start-up: wall time of a very short run from the command line, and of the imports.

Prints, medians of 3 fresh processes after one warm-up run (numba's cache and the OS's file
cache warm): the wall time of

    cable-sim run scenes/cantilever_swing.toml --set scene.duration=0.01
              --set solver.error_estimate='"none"'

(as ``python -m cable_sim.cli``), with the kernels it chose, and the import time of
``cable_sim.cli`` and ``cable_sim.runs.job``.  Bar (issue 14): the command under 1.5 s.
"""

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cantilever_swing.toml"
COMMAND = [sys.executable, "-m", "cable_sim.cli", "run", str(SCENE), "--set",
           "scene.duration=0.01", "--set", 'solver.error_estimate="none"']
TARGET_S = 1.5
REPEATS = 3


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    return env


def command_wall():
    """Median wall seconds of ``COMMAND`` and the kernels its summary reports."""
    walls = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        subprocess.run(COMMAND, env=_env(), cwd=ROOT, check=True, capture_output=True)
        walls.append(time.perf_counter() - t)
    out = subprocess.run(COMMAND + ["--json"], env=_env(), cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return statistics.median(walls), json.loads(out)["solver"].get("kernels", "unreported")


def import_time(module):
    """Median seconds of ``import module`` in a fresh interpreter (after its start-up)."""
    code = (f"import time; t = time.perf_counter(); import {module}; "
            "print(time.perf_counter() - t)")
    return statistics.median(
        float(subprocess.run([sys.executable, "-c", code], env=_env(), cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout)
        for _ in range(REPEATS))


if __name__ == "__main__":
    subprocess.run(COMMAND, env=_env(), cwd=ROOT, check=True, capture_output=True)  # warm-up
    wall, kernels = command_wall()
    print(f"cable-sim run cantilever_swing, 0.01 s: {wall:.3f} s wall (median of {REPEATS}, "
          f"{kernels} kernels); target {TARGET_S} s, ratio {wall / TARGET_S:.2f} "
          f"({'ok' if wall < TARGET_S else 'ABOVE'})")
    for module in ("cable_sim.cli", "cable_sim.runs.job"):
        print(f"import {module}: {import_time(module):.3f} s (median of {REPEATS})")
