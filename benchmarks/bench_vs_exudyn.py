"""Accuracy against cost, cable-sim against Exudyn, on scenes/cantilever_swing.toml (issue 14).

Run: ``python benchmarks/bench_vs_exudyn.py [--repeat N]`` (Exudyn 1.13.6: ``pip install -e
'.[bench]'``, which ``make bench`` does).

The scene (dt = 1e-3 s, 2 s: the clamp swings 90 degrees and back in 1 s, then the cable rings
down) runs in both codes on meshes of 1, 2, 3, 4, 6, 8 and 12 elements: cable-sim in this
process, Exudyn (``benchmarks/exudyn_swing.py``, its ``ObjectANCFCable``) in one child process
kept for the whole benchmark; the runs interleave (a cable-sim run, then the Exudyn run of the
same mesh, every mesh, ``--repeat`` rounds), so both codes see the same load, and each
figure is the median over the rounds.

Measured quantity: the peak over the run (t = 0 included) of the top-fibre (z = +h/2) axial
strain at the clamp.  cable-sim's default element (ancf_cable) records the engineering fibre
strain, its clamp value recovered from the clamp's reaction; Exudyn's side gives the same
measure (``eps + K_y h/2``); ancf3243, the paper's element, records the Green-Lagrange strain
``e + e^2/2`` (recovered between element mid-points) and is compared with the Green-Lagrange
form of the reference.  Errors are against one reference both codes converge to: each code's
limit from a fine mesh (32 and 64 elements; Exudyn's extrapolated with its order, 2; cable-sim's
changes by < 1e-8 relative between them), the reference their mean, its uncertainty half their
gap (both printed).

CPU time: ``time.process_time`` of the solve, from the scene's data to the recorded strain
history: the model's build, the installed (static) state, the 2000 steps and the recording of
the strain at every step; in cable-sim that is ``cable_sim.runs.simulate.simulate``, in
Exudyn the system's build, ``SolveStatic``, the dynamic solve and the strain from the sensors
(``cpu_total_s``).  Not included: imports, and a 10-step warm-up run of every mesh in both
codes before the timed rounds (numba loads or compiles its kernels there).  The dynamic
solve alone (cable-sim: from the observers' t = 0 call to the end) is printed beside it.
Threaded BLAS is off in both processes (``OPENBLAS_NUM_THREADS=1``; its idle threads count in
process time).  Time to a bound: the CPU time of the cheapest mesh whose |error| is within it
(no interpolation between meshes); the target is cable-sim / Exudyn <= 1.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# imported after the BLAS setting
from cable_sim.mechanics.strain import Point
from cable_sim.runs.life import strain_recovery
from cable_sim.runs.observers import PointRecorder
from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cantilever_swing.toml"
EXUDYN = Path(__file__).with_name("exudyn_swing.py")
MESHES = (1, 2, 3, 4, 6, 8, 12)
CONTRAST = ("ancf3243", (3, 6, 12, 24))
FINE = (32, 64)
BOUNDS = (0.01, 0.05)
#: Strain measure each cable-sim element records in ``axial_strain``.
MEASURE = {"ancf_cable": "engineering", "ancf3243": "Green-Lagrange",
           "ancf3333": "Green-Lagrange"}


class _Clock:
    """Observer that notes the process time of its first call (the t = 0 state, after the
    build and the installed state): the dynamic solve is what follows."""

    every_step = True

    def __init__(self):
        self.start = None

    def __call__(self, sim, state):
        if self.start is None:
            self.start = time.process_time()

    def observe(self, sim, block):
        """Blocks of steps: nothing to note."""


def run_cable_sim(elements, element=None, duration=2.0):
    """One cable-sim run of the swing scene: peak clamp top-fibre strain and CPU times."""
    over = [f"cable.elements={elements}", f"scene.duration={duration}",
            'solver.error_estimate="none"'] + ([f'cable.element="{element}"'] if element else [])
    scene = load_scene(SCENE, over)
    rec, clock = {}, _Clock()

    def setup(sim):
        h = sim.cable.element.section.extent_z
        rec["r"] = PointRecorder(sim.cable, [Point("clamp_top", 0, 0.0, 0.0, h)],
                                 every_step=True, recovery=strain_recovery(scene),
                                 model=sim.model)
        return [rec["r"], clock]

    c0 = time.process_time()
    summary, _, _ = simulate(scene, setup=setup)
    c1 = time.process_time()
    eps = rec["r"].series("axial_strain")[:, 0]
    return {"peak": float(eps.max()), "cpu_s": c1 - c0, "dynamic_cpu_s": c1 - clock.start,
            "steps": summary["steps"], "element": scene.cable.element,
            "recovery": strain_recovery(scene)}


class ExudynProcess:
    """``exudyn_swing.py --serve`` in a child process: one JSON line a run each way."""

    def __init__(self, python):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        self.proc = subprocess.Popen([python, str(EXUDYN), "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env)

    def run(self, elements, duration=2.0):
        """``run_exudyn_swing(elements, dt=1e-3, duration)``'s result dict."""
        self.proc.stdin.write(json.dumps({"n_elements": elements, "duration": duration}) + "\n")
        self.proc.stdin.flush()
        while True:
            line = self.proc.stdout.readline()
            if not line:
                sys.exit(f"the Exudyn process ended (exit {self.proc.wait()}); is exudyn "
                         "installed? pip install -e '.[bench]'")
            if line.startswith("{"):
                break
            sys.stderr.write(line)  # Exudyn's own messages, if any
        out = json.loads(line)
        if "error" in out:
            sys.exit(f"Exudyn, {elements} elements: {out['error']}")
        return out

    def close(self):
        """End the child (end of its input)."""
        self.proc.stdin.close()
        self.proc.wait()


def median(rows, key):
    """Median of one key over repeated result dicts."""
    return statistics.median(r[key] for r in rows)


def richardson(coarse, fine, order):
    """Limit of a value converging as h^order from its values at h and h/2."""
    return fine + (fine - coarse) / (2 ** order - 1)


def to_bound(costs, errors, bound):
    """(CPU s, mesh) of the cheapest mesh whose |error| <= bound, or (None, None)."""
    ok = [(costs[n], n) for n in costs if abs(errors[n]) <= bound]
    return min(ok) if ok else (None, None)


def main(argv=None):
    """Measure and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="interleaved rounds (median kept)")
    ap.add_argument("--exudyn-python", default=sys.executable,
                    help="interpreter with exudyn 1.13.6 (default: this one)")
    args = ap.parse_args(argv)
    default = load_scene(SCENE)
    el = default.cable.element
    print(f"scene {SCENE.relative_to(ROOT)}: dt = {default.solver.dt:g} s, "
          f"{default.scene.duration:g} s; cable-sim's default element: {el} (the scene sets "
          f"none), clamp strain recovery {strain_recovery(default)!r}, measure "
          f"{MEASURE[el]}")
    ex = ExudynProcess(args.exudyn_python)
    load0 = os.getloadavg()
    try:
        # warm-up: numba's kernels (cable-sim), the module and the solver (Exudyn), every mesh
        for n in MESHES + FINE:
            run_cable_sim(n, duration=0.01)
            ex.run(n, duration=0.01)
        for n in CONTRAST[1]:
            run_cable_sim(n, CONTRAST[0], duration=0.01)
        fine_cs = {n: run_cable_sim(n) for n in FINE}
        fine_ex = {n: ex.run(n) for n in FINE}
        cs, exu, con = ({n: [] for n in MESHES}, {n: [] for n in MESHES},
                        {n: [] for n in CONTRAST[1]})
        for _ in range(args.repeat):
            for n in MESHES:
                cs[n].append(run_cable_sim(n))
                exu[n].append(ex.run(n))
            for n in CONTRAST[1]:
                con[n].append(run_cable_sim(n, CONTRAST[0]))
        version = exu[MESHES[0]][0]["exudyn_version"]
    finally:
        ex.close()
    load1 = os.getloadavg()

    a, b = FINE
    lim_cs = fine_cs[b]["peak"]
    lim_ex = richardson(fine_ex[a]["peak_strain"], fine_ex[b]["peak_strain"], 2)
    ref = 0.5 * (lim_cs + lim_ex)
    ref_gl = ref + 0.5 * ref * ref
    print(f"Exudyn {version}; {args.repeat} interleaved rounds; load average "
          f"{load0[0]:.2f} before, {load1[0]:.2f} after (1 min), {os.cpu_count()} CPUs")
    print(f"reference (engineering): cable-sim {b} el {lim_cs:.8e} ({a} el "
          f"{fine_cs[a]['peak']:.8e}); Exudyn {a}/{b} el {fine_ex[a]['peak_strain']:.8e} / "
          f"{fine_ex[b]['peak_strain']:.8e}, extrapolated (order 2) {lim_ex:.8e}")
    print(f"  R = {ref:.8e} (the mean; +-{100 * abs(lim_cs - lim_ex) / 2 / ref:.4f} % = half "
          f"the codes' gap); Green-Lagrange form R + R^2/2 = {ref_gl:.8e}")
    print("CPU s: median process time of the solve (build, installed state, 2000 steps, "
          "strain recording); dyn: the dynamic solve alone; [min-max] over the rounds")
    print(f"{'elements':>8} | {'cable-sim ' + el + ' peak':>24} {'error':>8} {'CPU s':>7} "
          f"{'[min-max]':>13} {'dyn':>6} | {'Exudyn peak':>12} {'error':>8} {'CPU s':>7} "
          f"{'[min-max]':>13} {'dyn':>6} | {'CPU ratio':>9}")
    err_cs, err_ex, cpu_cs, cpu_ex = {}, {}, {}, {}
    for n in MESHES:
        c, e = cs[n], exu[n]
        pc, pe = c[0]["peak"], e[0]["peak_strain"]
        err_cs[n], err_ex[n] = pc / ref - 1, pe / ref - 1
        cpu_cs[n], cpu_ex[n] = median(c, "cpu_s"), median(e, "cpu_total_s")
        rc = f"[{min(r['cpu_s'] for r in c):.3f}-{max(r['cpu_s'] for r in c):.3f}]"
        re_ = (f"[{min(r['cpu_total_s'] for r in e):.3f}-"
               f"{max(r['cpu_total_s'] for r in e):.3f}]")
        print(f"{n:>8} | {pc:>24.6e} {100 * err_cs[n]:>+7.3f}% {cpu_cs[n]:>7.3f} {rc:>13} "
              f"{median(c, 'dynamic_cpu_s'):>6.3f} | {pe:>12.6e} {100 * err_ex[n]:>+7.3f}% "
              f"{cpu_ex[n]:>7.3f} {re_:>13} {median(e, 'cpu_s'):>6.3f} | "
              f"{cpu_cs[n] / cpu_ex[n]:>9.2f}", flush=True)
    print(f"contrast: cable-sim {CONTRAST[0]} (the paper's element; Green-Lagrange, "
          f"recovery {con[CONTRAST[1][0]][0]['recovery']!r}), error against R's "
          "Green-Lagrange form")
    print(f"{'elements':>8} | {'peak':>12} {'error':>8} {'CPU s':>7} {'dyn':>6}")
    for n in CONTRAST[1]:
        p = con[n][0]["peak"]
        print(f"{n:>8} | {p:>12.6e} {100 * (p / ref_gl - 1):>+7.3f}% "
              f"{median(con[n], 'cpu_s'):>7.3f} {median(con[n], 'dynamic_cpu_s'):>6.3f}")
    print("time to a bound: CPU s of the cheapest mesh within it (bar: cable-sim / Exudyn "
          "<= 1)")
    for bound in BOUNDS:
        tc, nc = to_bound(cpu_cs, err_cs, bound)
        te, ne = to_bound(cpu_ex, err_ex, bound)
        if tc is None or te is None:
            print(f"  {100 * bound:g} %: cable-sim {nc}, Exudyn {ne} (no mesh within it)")
            continue
        ratio = tc / te
        print(f"  {100 * bound:g} % clamp strain: cable-sim {tc:.3f} s ({nc} el), Exudyn "
              f"{te:.3f} s ({ne} el); ratio {ratio:.2f} {'ok' if ratio <= 1 else 'ABOVE'}")


if __name__ == "__main__":
    main()
