"""Speed of scenes/cantilever_swing.toml (dt = 1e-3 s, 2 s): the stepping loop and the command.

Run: ``python benchmarks/bench_swing.py [--repeat N]``.

For 3, 16, 48 and 200 elements (the default element), interleaved over ``--repeat`` rounds,
medians printed:

* loop: wall time of ``simulate`` in this process after a warm-up run of the same mesh
  (kernels loaded or compiled, caches warm), its real-time factor (simulated s / wall s), its
  CPU time and Newton iterations per step; the numpy reference kernels beside it at 3 and 16
  elements only (they take seconds beyond);
* command: ``cable-sim run scenes/cantilever_swing.toml --json --set
  solver.error_estimate='"none"' --set cable.elements=N`` as a subprocess (what a user
  types): ``run_time_s`` from its JSON (the whole command's wall time from the package's
  import), its real-time factor (2 s / run_time_s) with the bar, ``solve_time_s`` (the run),
  the process's wall time (interpreter start-up included) and its CPU time;
* cost per element-step, us: ``solve_time_s / (steps x elements)`` of the command, and the
  loop's wall time per element-step; flat from 16 elements on if the cost is linear in the mesh.

Bars (issue 14), on the command's real-time factor: >= 10 at 3 elements, >= 5 at 16, >= 2 at
48, >= 0.5 at 200.  The machine's speed and load average are printed: wall times on a shared
host count other processes' time, the CPU column does not.
"""

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cantilever_swing.toml"
MESHES = (3, 16, 48, 200)
NUMPY_MESHES = (3, 16)
#: Command real-time factor bars (issue 14): elements -> RTF.
BARS = {3: 10.0, 16: 5.0, 48: 2.0, 200: 0.5}


def measure_loop(elements, kernels="numba", duration=2.0):
    """Wall and CPU s, real-time factor, Newton iterations per step, steps of one in-process
    run."""
    over = [f"cable.elements={elements}", f'solver.kernels="{kernels}"',
            'solver.error_estimate="none"']
    scene = load_scene(SCENE, over + [f"scene.duration={duration}"])
    simulate(load_scene(SCENE, over + ["scene.duration=0.01"]))   # compile / warm caches
    t0, c0 = time.perf_counter(), time.process_time()
    s, _, _ = simulate(scene)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"wall_s": wall, "cpu_s": cpu, "rtf": s["simulated_time_s"] / wall,
            "newton_per_step": s["newton_iterations"] / s["steps"], "steps": s["steps"]}


def command():
    """The ``cable-sim`` console script beside this interpreter, else ``python -m cable_sim``."""
    script = Path(sys.executable).with_name("cable-sim")
    if script.exists():
        return [str(script)]
    found = shutil.which("cable-sim")
    return [found] if found else [sys.executable, "-m", "cable_sim"]


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def measure_command(elements, duration=None):
    """One ``cable-sim run ... --json`` subprocess: its JSON figures, wall and CPU time."""
    args = command() + ["run", "scenes/cantilever_swing.toml", "--json", "--set",
                        'solver.error_estimate="none"', "--set", f"cable.elements={elements}"]
    if duration is not None:
        args += ["--set", f"scene.duration={duration}"]
    cpu0, t0 = _children_cpu(), time.perf_counter()
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, check=False)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if p.returncode != 0:
        sys.exit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
    s = json.loads(p.stdout)
    return {"run_time_s": s["run_time_s"], "solve_time_s": s["solve_time_s"],
            "rtf": s["simulated_time_s"] / s["run_time_s"], "steps": s["steps"],
            "process_wall_s": wall, "process_cpu_s": cpu,
            "per_element_step_us": 1e6 * s["solve_time_s"] / (s["steps"] * elements)}


def machine_speed():
    """Seconds for 3e6 iterations of a pure-Python loop: this VM's speed varies with its
    host, and the per-step cost of a small mesh is mostly interpreter time."""
    t0 = time.perf_counter()
    s = 0
    for i in range(3_000_000):
        s += i
    return time.perf_counter() - t0


def med(rows, key):
    """Median of one key over repeated result dicts."""
    return statistics.median(r[key] for r in rows)


def main(argv=None):
    """Measure and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="interleaved rounds (median kept)")
    args = ap.parse_args(argv)
    print(f"machine: {machine_speed():.3f} s for the reference loop (0.15-0.2 s on a current "
          f"desktop core; larger is a slower host); {os.cpu_count()} CPUs")
    print(f"command: {' '.join(command())} run ... (cable_sim from "
          f"{Path(sys.modules['cable_sim'].__file__).parent})")
    for n in MESHES:
        measure_command(n, duration=0.01)   # the kernels' disk cache and the page cache
    load0 = os.getloadavg()
    loop = {(n, k): [] for n in MESHES for k in ("numba", "numpy") if k == "numba"
            or n in NUMPY_MESHES}
    cmd = {n: [] for n in MESHES}
    for _ in range(args.repeat):
        for n in MESHES:
            loop[n, "numba"].append(measure_loop(n))
            cmd[n].append(measure_command(n))
            if n in NUMPY_MESHES:
                loop[n, "numpy"].append(measure_loop(n, "numpy"))
    load1 = os.getloadavg()
    print(f"{args.repeat} interleaved rounds, medians; load average {load0[0]:.2f} before, "
          f"{load1[0]:.2f} after (1 min)")
    print(f"{'':>8} | {'loop (in-process, warm)':^47} | "
          f"{'cable-sim run --json (subprocess)':^76}")
    print(f"{'elements':>8} | {'kernels':>7} {'wall s':>7} {'RTF':>7} {'CPU s':>6} "
          f"{'Newton/step':>11} "
          f"{'us/el-step':>10} | {'run_time_s':>10} {'RTF':>6} {'bar':>5} {'':>5} "
          f"{'solve_time_s':>12} {'process wall s':>14} {'CPU s':>6} {'us/el-step':>10}")
    for n in MESHES:
        c = cmd[n]
        rtf = med(c, "rtf")
        ok = "ok" if rtf >= BARS[n] else "BELOW"
        for k in ("numba", "numpy"):
            if (n, k) not in loop:
                continue
            r = loop[n, k]
            left = (f"{n:>8} | {k:>7} {med(r, 'wall_s'):>7.3f} {med(r, 'rtf'):>7.2f} "
                    f"{med(r, 'cpu_s'):>6.3f} "
                    f"{med(r, 'newton_per_step'):>11.2f} "
                    f"{1e6 * med(r, 'wall_s') / (r[0]['steps'] * n):>10.2f} | ")
            if k == "numba":
                right = (f"{med(c, 'run_time_s'):>10.3f} {rtf:>6.2f} {BARS[n]:>5g} {ok:>5} "
                         f"{med(c, 'solve_time_s'):>12.3f} {med(c, 'process_wall_s'):>14.3f} "
                         f"{med(c, 'process_cpu_s'):>6.2f} {med(c, 'per_element_step_us'):>10.2f}")
            else:
                right = "(numpy reference kernels: loop only)"
            print(left + right, flush=True)
    print("bars (issue 14): command RTF >= 10 at 3 elements, >= 5 at 16, >= 2 at 48, "
          ">= 0.5 at 200")


if __name__ == "__main__":
    main()
