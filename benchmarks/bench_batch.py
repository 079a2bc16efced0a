"""Batch throughput: runs per minute of ``cable-sim batch`` with 1 and 2 local workers.

Run: ``python benchmarks/bench_batch.py [--manifest M] [--workers 1 2] [--repeat N]``.

The default manifest is the shipped sweep, ``scenes/batch_paper_sweep.toml``: 8 runs of the
paper scene (dt = 2 ms, two 4 s cycles, step-doubling error estimate).  Each measurement
starts a fresh process pool into an empty results folder (nothing is resumed), so the wall
time includes spawning the workers and importing cable-sim in them, as a user's batch does.
The figure is runs per minute of wall time (best of ``--repeat``) and the speed-up over 1
worker; the bar is a speed-up of at least 1.7 with 2 workers.

The CPU time the workers used, over ``wall time x workers``, shows whether they had their
cores: well below 1 means other processes took CPU (the speed-up then says more about the
machine than about the batch).  The load average before each measurement is printed too.
The results of every measurement are checked to be identical (same runs, same lives).
"""

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

from cable_sim.batch.runner import run_batch

ROOT = Path(__file__).resolve().parents[1]


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def measure(manifest, workers):
    """One batch into a fresh folder: (wall s, worker CPU s, lives by run name)."""
    with tempfile.TemporaryDirectory() as tmp:
        load = os.getloadavg()[0]
        cpu0, t0 = _children_cpu(), time.perf_counter()
        res = run_batch(manifest, Path(tmp) / "out", workers=workers, progress=False)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if res.failed:
        errors = sorted({e["error"] for e in res.results["runs"] if e["error"]})
        sys.exit(f"{res.failed} runs failed (the benchmark needs a clean manifest): "
                 + "; ".join(errors))
    lives = {e["name"]: e["life_repeats"] for e in res.results["runs"]}
    return wall, cpu, load, lives


def main(argv=None):
    """Measure and print the throughput table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", type=Path, default=ROOT / "scenes" / "batch_paper_sweep.toml",
                    help="batch manifest to run (default: the shipped paper sweep)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="worker counts to measure, the first is the speed-up's reference")
    ap.add_argument("--repeat", type=int, default=1, help="measurements per worker count, "
                    "best kept")
    args = ap.parse_args(argv)
    print(f"manifest {args.manifest}, {os.cpu_count()} CPUs")
    print(f"{'workers':>7} {'runs':>5} {'wall s':>8} {'runs/min':>9} {'speed-up':>9} "
          f"{'CPU/(wall*workers)':>19} {'load avg':>9}")
    ref_wall, ref_lives = None, None
    for w in args.workers:
        best = None
        for _ in range(args.repeat):
            wall, cpu, load, lives = measure(args.manifest, w)
            if ref_lives is not None and lives != ref_lives:
                sys.exit(f"results with {w} workers differ from {args.workers[0]} worker(s)")
            ref_lives = lives
            if best is None or wall < best[0]:
                best = (wall, cpu, load)
        wall, cpu, load = best
        ref_wall = ref_wall or wall
        n = len(ref_lives)
        print(f"{w:>7} {n:>5} {wall:>8.1f} {60 * n / wall:>9.2f} {ref_wall / wall:>9.2f} "
              f"{cpu / (wall * w):>19.2f} {load:>9.2f}", flush=True)
    print("bar: speed-up >= 1.7 with 2 workers")


if __name__ == "__main__":
    main()
