"""The live face without ROS: ``LiveSimulation`` fed the paper scene's motion at a robot's
sample rate, its real-time factor (simulated seconds per wall second of stepping and
counting, as the node reports it) and the wall time of the whole feed.

Run: ``python benchmarks/bench_live.py [--rates 500 1000] [--duration 8] [--set KEY=VALUE]``.
Bars (issue 14): real-time factor >= 3 at 500 Hz and >= 2 at 1 kHz, on one core, at the
paper scene's shipped mesh.  Samples are the scene's own trajectory (rest-to-rest quintic
moves) at the rate, stamped exactly; the feed's own cost (building messages) is not
counted by the factor, which is the node's figure.
"""

import argparse
import os
import time
from pathlib import Path

import numpy as np

from cable_sim.mechanics.trajectory import Trajectory
from cable_sim.runs.live import LiveSimulation
from cable_sim.scene import load_scene

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "paper_robot.toml"
BARS = {500: 3.0, 1000: 2.0}


def measure(scene, rate, duration):
    """(real-time factor, feed wall s, steps, predicted life s) of one live feed."""
    live = LiveSimulation(scene)
    tr = scene.trajectory
    cycle = tr.times[-1] - tr.times[0]
    motion = Trajectory(list(tr.joints), np.asarray(tr.times, float),
                        np.asarray(tr.positions, float), None, "quintic",
                        int(duration // cycle) + 1)
    t = np.arange(0.0, duration, 1.0 / rate)
    q, _, _ = motion.sample(t)
    t0 = time.perf_counter()
    for k in range(len(t)):
        live.feed(float(t[k]), tr.joints, q[k])
    live.flush()
    wall = time.perf_counter() - t0
    rep = live.report()
    return live.realtime_factor(), wall, live.health.steps, rep["predicted_life_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[500, 1000])
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args()
    scene = load_scene(SCENE, args.overrides)
    print(f"scene {SCENE.name}: {scene.cable.elements} x {scene.cable.element}, dt = "
          f"{scene.solver.dt:g} s, {args.duration:g} s of motion; load average "
          f"{os.getloadavg()[0]:.2f}")
    print(f"{'rate Hz':>8} {'RTF':>7} {'bar':>5} {'':>6} {'feed wall s':>12} {'steps':>7} "
          f"{'life h':>9}")
    for rate in args.rates:
        rtf, wall, steps, life = measure(scene, rate, args.duration)
        bar = BARS.get(int(rate))
        ok = "" if bar is None else ("ok" if rtf >= bar else "BELOW")
        print(f"{rate:>8g} {rtf:>7.2f} {bar or '':>5} {ok:>6} {wall:>12.2f} {steps:>7d} "
              f"{life / 3600:>9.4g}", flush=True)


if __name__ == "__main__":
    main()
