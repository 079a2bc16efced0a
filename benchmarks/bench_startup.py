"""Start-up: wall time of a very short run from the command line, and of the imports.

Prints, medians of 3 fresh processes after one warm-up run (numba's cache and the OS's file
cache warm): the wall time of

    cable-sim run scenes/cantilever_swing.toml --set scene.duration=0.01
              --set solver.error_estimate='"none"'

(as ``python -m cable_sim.cli``), with the kernels it chose, and the import time of
``cable_sim.cli`` and ``cable_sim.runs.job``.  Bar (issue 14): the command under 1.5 s.

Then the floor that no change in cable-sim removes, in fresh interpreters: importing numpy,
scipy.linalg and numba, and numba's start-up on its first call of a cached kernel (its
target's registries, LAPACK through scipy.linalg, loading one tiny cached function), and
what that floor leaves of the swing scene's 2 s: the best real-time factor of any run that
imports numba.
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


FLOOR_KERNEL = """
import time
t0 = time.perf_counter()
import numpy, scipy.linalg, numba
t1 = time.perf_counter()

@numba.njit(cache=True)
def one(x):
    return x[0] + 1.0

one(numpy.ones(2))
print(t1 - t0, time.perf_counter() - t1)
"""


def numba_floor():
    """Median seconds of (imports of numpy, scipy.linalg, numba; numba's first call of a
    cached kernel) in fresh interpreters, its cache warmed by one run first."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "floor_kernel.py"
        src.write_text(FLOOR_KERNEL)
        env = dict(_env(), NUMBA_CACHE_DIR=str(Path(tmp) / "cache"))
        rows = [[float(x) for x in subprocess.run(
            [sys.executable, str(src)], env=env, cwd=tmp, check=True, capture_output=True,
            text=True).stdout.split()] for _ in range(REPEATS + 1)][1:]
    return statistics.median(r[0] for r in rows), statistics.median(r[1] for r in rows)


if __name__ == "__main__":
    subprocess.run(COMMAND, env=_env(), cwd=ROOT, check=True, capture_output=True)  # warm-up
    wall, kernels = command_wall()
    print(f"cable-sim run cantilever_swing, 0.01 s: {wall:.3f} s wall (median of {REPEATS}, "
          f"{kernels} kernels); target {TARGET_S} s, ratio {wall / TARGET_S:.2f} "
          f"({'ok' if wall < TARGET_S else 'ABOVE'})")
    for module in ("cable_sim.cli", "cable_sim.runs.job"):
        print(f"import {module}: {import_time(module):.3f} s (median of {REPEATS})")
    imports, first = numba_floor()
    floor = imports + first
    print(f"floor: import numpy, scipy.linalg, numba {imports:.3f} s + numba's first call of a "
          f"cached kernel {first:.3f} s = {floor:.3f} s (medians of {REPEATS}); a 2 s scene run "
          f"with numba kernels cannot pass a real-time factor of {2.0 / floor:.1f}")
