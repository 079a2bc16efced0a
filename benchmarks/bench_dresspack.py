"""A routed dress pack through the command a user runs: the KR16 scene's time per step.

Prints, for ``scenes/kr16_dresspack.toml`` (spring, guide ring, bracket clip, contact with
the wrist; ``ancf3333``) on 8 and 16 elements, the first ``DURATION`` s of its cycle with no
error estimate, medians of ``REPEATS`` fresh processes:

    cable-sim run scenes/kr16_dresspack.toml --json --set scene.duration=2
              --set solver.error_estimate='"none"' --set cable.elements=N

the command's ``run_time_s`` and ``solve_time_s`` (the run: installed state, steps,
observers), the real-time factor of the command, the steps and Newton iterations, and the
run's milliseconds a step and microseconds an element-step.  Routed scenes are stepped in
Python (the compiled loop takes clamps, brackets and driven links only): these figures
are the ones to move when that changes.  No bar (issue 14's bars are the swing scene's).
"""

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "kr16_dresspack.toml"
DURATION = 2.0
REPEATS = 2
MESHES = (8, 16)


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    return env


def run(elements):
    """The summaries of ``REPEATS`` fresh runs of the scene on ``elements`` elements."""
    cmd = [sys.executable, "-m", "cable_sim.cli", "run", str(SCENE), "--json",
           "--set", f"scene.duration={DURATION}", "--set", 'solver.error_estimate="none"',
           "--set", f"cable.elements={elements}"]
    return [json.loads(subprocess.run(cmd, env=_env(), cwd=ROOT, check=True,
                                      capture_output=True, text=True).stdout)
            for _ in range(REPEATS)]


def main():
    """Print the figures of every mesh."""
    print(f"KR16 dress pack, first {DURATION:g} s of the cycle, no error estimate "
          f"(medians of {REPEATS} processes)")
    print(f"{'elements':>8} {'command s':>10} {'run s':>8} {'RTF':>6} {'steps':>6} "
          f"{'Newton':>7} {'ms/step':>8} {'us/el-step':>11} kernels")
    for n in MESHES:
        s = run(n)
        cmd = statistics.median(x["run_time_s"] for x in s)
        solve = statistics.median(x["solve_time_s"] for x in s)
        steps, its = s[0]["steps"], s[0]["newton_iterations"]
        print(f"{n:>8} {cmd:>10.2f} {solve:>8.2f} {s[0]['simulated_time_s'] / cmd:>6.2f} "
              f"{steps:>6} {its:>7} {1e3 * solve / steps:>8.2f} "
              f"{1e6 * solve / (steps * n):>11.0f} {s[0]['solver'].get('kernels', '?')}")


if __name__ == "__main__":
    main()
