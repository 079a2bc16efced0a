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

Per-run overhead: the batch's wall time per run (``wall x workers / runs``) less the run's own
``solve_time_s`` (its summary's: the main run's ``simulate``), mean over the runs; the bar is
0.5 s.  It is split into what the runs' summaries say: the error-estimate companions
(``error_estimate.companion_run_time_s``), the life and the rest of ``run_job``
(``run_time_s`` less the two), the worker's wrapping of the result (``batch.wall_time_s`` less
``run_time_s``), and the pool's share, the rest: spawning the workers and importing cable-sim
in them (once a worker: a ``ProcessPoolExecutor`` worker takes run after run), handing tasks
and results across, writing the records and the results, and workers idle at the end.
"""

import argparse
import json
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
        summaries = [json.loads((Path(tmp) / "out" / e["summary"]).read_text())
                     for e in res.results["runs"]]
    lives = {e["name"]: e["life_repeats"] for e in res.results["runs"]}
    return wall, cpu, load, lives, times(summaries)


def times(summaries):
    """Mean per-run seconds from the runs' summaries: solve, companions, the rest of the
    job (life), the worker's wrapping; and the largest and smallest solve."""
    def mean(xs):
        xs = list(xs)
        return sum(xs) / len(xs)
    solve = [s["solve_time_s"] for s in summaries]
    comp = [(s.get("error_estimate") or {}).get("companion_run_time_s") or 0.0
            for s in summaries]
    job = [s["run_time_s"] for s in summaries]
    worker = [s["batch"]["wall_time_s"] for s in summaries]
    return {"solve": mean(solve), "companions": mean(comp),
            "life": mean(j - a - b for j, a, b in zip(job, solve, comp)),
            "wrap": mean(w - j for w, j in zip(worker, job)), "worker": mean(worker),
            "solve_min": min(solve), "solve_max": max(solve)}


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
    split = {}
    for w in args.workers:
        best = None
        for _ in range(args.repeat):
            wall, cpu, load, lives, t = measure(args.manifest, w)
            if ref_lives is not None and lives != ref_lives:
                sys.exit(f"results with {w} workers differ from {args.workers[0]} worker(s)")
            ref_lives = lives
            if best is None or wall < best[0]:
                best = (wall, cpu, load, t)
        wall, cpu, load, t = best
        ref_wall = ref_wall or wall
        n = len(ref_lives)
        split[w] = (wall * w / n, t)
        print(f"{w:>7} {n:>5} {wall:>8.1f} {60 * n / wall:>9.2f} {ref_wall / wall:>9.2f} "
              f"{cpu / (wall * w):>19.2f} {load:>9.2f}", flush=True)
    print("bar: speed-up >= 1.7 with 2 workers")
    print("per-run overhead = wall x workers / runs - the run's solve_time_s (means, s; bar "
          "<= 0.5 s); its parts:")
    print(f"{'workers':>7} {'wall/run':>9} {'solve':>7} {'[min-max]':>13} {'overhead':>9} "
          f"{'bar':>5} | {'companions':>10} {'life etc.':>9} {'wrap':>6} {'pool':>6}")
    for w, (per_run, t) in split.items():
        over = per_run - t["solve"]
        spread = f"[{t['solve_min']:.2f}-{t['solve_max']:.2f}]"
        print(f"{w:>7} {per_run:>9.2f} {t['solve']:>7.2f} {spread:>13} {over:>9.2f} "
              f"{'ok' if over <= 0.5 else 'BELOW':>5} | {t['companions']:>10.2f} "
              f"{t['life']:>9.2f} {t['wrap']:>6.2f} {per_run - t['worker']:>6.2f}")
    print("companions: the error estimate's runs; life etc.: run_job less the run and the "
          "companions; wrap: the worker's JSON of the summary; pool: the rest (spawn, imports, "
          "tasks and results across, records, idle workers)")


if __name__ == "__main__":
    main()
