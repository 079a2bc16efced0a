"""The stiff and extreme cases users need before trusting the solver (the README table).

Each case is the shipped swing scene with overrides.  A case passes when it runs with
finite coordinates and bounded energy, or stops with a ``SolverError`` naming its cause.
``python benchmarks/extreme_cases.py [name ...]`` prints the table at full durations (1000 s
of ringing included); the tests run each case briefly.
"""

import sys
import time
from pathlib import Path

import numpy as np

from cable_sim.runs.simulate import simulate
from cable_sim.scene import load_scene
from cable_sim.solvers.errors import SolverError

#: name -> overrides of scenes/cantilever_swing.toml
CASES = {
    "E = 4e8 Pa (paper)": [],
    "E = 1.2e11 Pa, same dt": ["cable.youngs_modulus=1.2e11", "cable.shear_modulus=6e10"],
    "L/h = 15 (paper)": [],
    "L/h = 300": ["cable.height=0.001", "cable.width=0.001", "cable.elements=8"],
    "clamp spinning at 20 rad/s": ["clamp.motion=\"spin\"", "clamp.rate=20.0", "clamp.ramp=0.2",
                                   "clamp.axis=[0.0, 0.0, 1.0]"],
    "180-degree fold (swing to pi in 0.4 s)": ["clamp.angle=3.141592653589793",
                                                "clamp.swing_time=0.4", "cable.elements=8"],
    "1000 s ringing": ["scene.duration=1000.0", "solver.output_every=100"],
}


class EnergyWatch:
    """Observer: kinetic + strain energy and the largest tip distance from the clamp."""

    def __init__(self):
        self.energy, self.reach = [], 0.0

    def __call__(self, sim, state):
        cab, md = sim.cable, sim.model
        nc = cab.n
        q, v = state.q[:nc], state.v[:nc]
        self.energy.append(0.5 * v @ (md.M_sp[:nc, :nc] @ v) + cab.strain_energy(q))
        tip = sim.tip_index
        self.reach = max(self.reach, float(np.linalg.norm(q[tip: tip + 3] - q[:3])))


def run_case(scene_path, overrides, duration=None):
    """Run one case; returns a dict for the table (status, figures, message)."""
    extra = [] if duration is None else [f"scene.duration={duration}"]
    scene = load_scene(scene_path, list(overrides) + extra)
    watch = EnergyWatch()
    t0 = time.perf_counter()
    try:
        summary, sim, _ = simulate(scene, [watch])
    except SolverError as exc:
        return {"status": "stopped", "message": str(exc), "wall_s": time.perf_counter() - t0}
    length = scene.cable.length
    e = np.array(watch.energy)
    bounded = bool(np.all(np.isfinite(e)) and watch.reach < 1.5 * length)
    return {"status": "stable" if bounded else "UNBOUNDED", "wall_s": time.perf_counter() - t0,
            "simulated_s": summary["simulated_time_s"], "steps": summary["steps"],
            "newton_per_step": summary["newton_iterations"] / max(summary["steps"], 1),
            "rejected_steps": summary["solver"]["rejected_steps"],
            "max_energy_J": float(e.max()), "final_energy_J": float(e[-1]),
            "max_reach_over_L": watch.reach / length}


SCENE = Path(__file__).resolve().parents[1] / "scenes" / "cantilever_swing.toml"

if __name__ == "__main__":
    only = sys.argv[1:]
    print("| case | result | simulated s | wall s | Newton/step | rejected steps | max reach/L |")
    print("|---|---|---|---|---|---|---|")
    for name, ov in CASES.items():
        if only and not any(o in name for o in only):
            continue
        r = run_case(SCENE, ov)
        if r["status"] == "stopped":
            print(f"| {name} | stopped: {r['message']} | | {r['wall_s']:.1f} | | | |")
        else:
            print(f"| {name} | {r['status']} | {r['simulated_s']:g} | {r['wall_s']:.1f} | "
                  f"{r['newton_per_step']:.2f} | {r['rejected_steps']} | "
                  f"{r['max_reach_over_L']:.3f} |", flush=True)
