"""Speed of the foundation's stepper on scenes/cantilever_swing.toml (dt = 1e-3).

Prints, for 3 and 16 elements: wall time of the dynamic run (after the installed state is
solved and the kernels are compiled), the real-time factor (simulated s / wall s), Newton
iterations per step, and the same for the numpy reference kernels.
Bar (issue 2): real-time factor >= 10 with 3 elements and >= 2 with 16, on one core.
"""

import time
from pathlib import Path

from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "cantilever_swing.toml"


def measure(elements, kernels, duration=2.0):
    """(wall s, real-time factor, Newton iterations per step) of one run."""
    scene = load_scene(SCENE, [f"cable.elements={elements}", f"solver.kernels=\"{kernels}\"",
                               f"scene.duration={duration}", "solver.error_estimate=\"none\""])
    simulate(load_scene(SCENE, [f"cable.elements={elements}", f"solver.kernels=\"{kernels}\"",
                                "scene.duration=0.01"]))          # compile / warm caches
    t0 = time.perf_counter()
    s, _, _ = simulate(scene)
    wall = time.perf_counter() - t0
    return wall, s["simulated_time_s"] / wall, s["newton_iterations"] / s["steps"]


def machine_speed():
    """Seconds for 3e6 iterations of a pure-Python loop: this VM's speed varies with its
    host, and the per-step cost of a small mesh is mostly interpreter time."""
    t0 = time.perf_counter()
    s = 0
    for i in range(3_000_000):
        s += i
    return time.perf_counter() - t0


if __name__ == "__main__":
    bars = {3: 10.0, 16: 2.0}
    print(f"machine: {machine_speed():.3f} s for the reference loop (0.15-0.2 s on a current "
          "desktop core; larger is a slower host)")
    print(f"{'elements':>8} {'kernels':>7} {'wall s':>8} {'RTF':>7} {'Newton/step':>12} {'bar':>5}")
    for ne in (3, 16):
        for k in ("numba", "numpy"):
            wall, rtf, nps = measure(ne, k)
            ok = "" if k == "numpy" else ("ok" if rtf >= bars[ne] else "BELOW")
            print(f"{ne:>8} {k:>7} {wall:>8.3f} {rtf:>7.2f} {nps:>12.2f} {bars[ne]:>5g} {ok}",
                  flush=True)
