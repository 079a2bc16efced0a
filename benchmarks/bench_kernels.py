"""Which kernels repay their loading: the figures behind ``solver.kernels = "auto"``.

Prints, medians of 3 (warm numba cache):

- the one-off cost of the compiled kernels in a fresh process (numba's import, its target
  initialisation and the cached dispatchers a run loads): the first run of a 2-step
  cantilever_swing with numba kernels less the second, less the same difference with numpy;
- the cost of one dynamic step, numpy Python stepper against numba (the compiled loop when
  the model qualifies), on cantilever_swing and paper_robot at several meshes: the time of a
  250-step run less a 50-step one, over 200;
- the static solve of cantilever_tip_load with both;

with the break-even run length measured and the one of the rule in
``cable_sim.runs.kernel_choice`` (which states the figures it uses), then the straight lines
``a + b * elements`` (s a step) through the swing figures.  CPU time (``process_time``): on
a shared machine it varies less than wall time, and loads and steps scale alike.
"""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cable_sim.runs.kernel_choice import ELEMENT_SAVING_S, LOAD_S, STEP_SAVING_S
from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"
SWING, ROBOT, TIP = (SCENES / f for f in ("cantilever_swing.toml", "paper_robot.toml",
                                           "cantilever_tip_load.toml"))

_FIRST_RUN = """
import time
from cable_sim.runs.kernel_choice import ELEMENT_SAVING_S, LOAD_S, STEP_SAVING_S
from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene
def run():
    sc = load_scene({scene!r}, ['solver.kernels="{kind}"', 'scene.duration=0.002',
                               'solver.error_estimate="none"'])
    t = time.process_time()
    simulate(sc)
    return time.process_time() - t
print(run() - run())
"""


def median(xs):
    return float(np.median(xs))


def first_run_extra(kind, scene=SWING):
    """Seconds the first run of a fresh process takes beyond the second (median of 3)."""
    code = _FIRST_RUN.format(scene=str(scene), kind=kind)
    return median([float(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                        text=True, check=True).stdout) for _ in range(3)])


def import_numba():
    """Seconds of ``import numba`` in a fresh process (median of 3)."""
    code = "import time; t = time.process_time(); import numba; print(time.process_time() - t)"
    return median([float(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                        text=True, check=True).stdout) for _ in range(3)])


def run_time(scene, kind, elements, duration, element="ancf_cable"):
    sc = load_scene(scene, [f"cable.elements={elements}", f'solver.kernels="{kind}"',
                            f"scene.duration={duration}", 'solver.error_estimate="none"',
                            f'cable.element="{element}"'])
    t = time.process_time()
    simulate(sc)
    return time.process_time() - t


def step_cost(scene, kind, elements, element="ancf_cable"):
    """Seconds a dynamic step (median of 3 differences of a 250- and a 50-step run)."""
    run_time(scene, kind, elements, 0.002, element)                        # warm
    return median([(run_time(scene, kind, elements, 0.25, element)
                    - run_time(scene, kind, elements, 0.05, element)) / 200 for _ in range(3)])


def static_cost(kind, elements):
    run_time(TIP, kind, elements, 0.0)
    return median([run_time(TIP, kind, elements, 0.0) for _ in range(3)])


if __name__ == "__main__":
    numba_import = import_numba()
    numpy_extra, numba_extra = first_run_extra("numpy"), first_run_extra("numba")
    load = numba_extra - numpy_extra
    print(f"import numba {numba_import:.3f} s; first-run extra: numba {numba_extra:.3f} s, "
          f"numpy {numpy_extra:.3f} s; load cost {load:.3f} s")
    print(f"{'scene':>25} {'elements':>8} {'numpy ms/step':>14} {'numba ms/step':>14} "
          f"{'saving ms':>10} {'break-even steps':>17} {'rule':>6}")
    fits = {"numpy": [], "numba": []}
    for scene, meshes, element in ((SWING, (3, 16, 48), "ancf_cable"),
                                   (ROBOT, (3, 16, 48), "ancf_cable"),
                                   (SWING, (96,), "ancf_cable"), (SWING, (3, 16), "ancf3243")):
        for ne in meshes:
            c = {k: step_cost(scene, k, ne, element) for k in ("numpy", "numba")}
            if scene == SWING and ne <= 48 and element == "ancf_cable":
                for k in c:
                    fits[k].append((ne, c[k]))
            saving = c["numpy"] - c["numba"]
            be = f"{load / saving:.0f}" if saving > 0 else "never"
            name = scene.stem + ("" if element == "ancf_cable" else f" {element}")
            rule = LOAD_S / (STEP_SAVING_S + ELEMENT_SAVING_S * ne)
            print(f"{name:>25} {ne:>8} {c['numpy'] * 1e3:>14.3f} {c['numba'] * 1e3:>14.3f} "
                  f"{saving * 1e3:>10.3f} {be:>17} {rule:>6.0f}", flush=True)
    for k, pts in fits.items():
        ne, c = np.array(pts).T
        b, a = np.polyfit(ne, c, 1)
        print(f"{k}: {a * 1e3:.3f} ms + {b * 1e6:.1f} us x elements a step")
    print(f"{'static':>16} {'elements':>8} {'numpy s':>14} {'numba s':>14}")
    for ne in (16, 48, 96, 200):
        print(f"{'tip_load':>16} {ne:>8} {static_cost('numpy', ne):>14.3f} "
              f"{static_cost('numba', ne):>14.3f}", flush=True)
