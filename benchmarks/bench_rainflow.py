"""Rainflow throughput: our batch and streaming counters beside the ``rainflow`` package.

Run: ``python benchmarks/bench_rainflow.py [--samples N] [--kind walk|noise|both]``.

Series: a Gaussian random walk (cumulative sum of standard normal steps) and white
noise (independent standard normal samples), 10 million samples by default, seed 0.
Each counter is timed on the same data in the same run; the figure is samples per
second of wall time, best of ``--repeat`` runs (one run for the slow ``rainflow``
package). numba's one-off compilation is done on a small warm-up series first and is
not included. The cycles of every counter are checked to be identical.
"""

import argparse
import time

import numpy as np
import rainflow

from cable_sim.fatigue import StreamingRainflow, count_cycles
from cable_sim.fatigue import _rainflow_kernels as rf_kernels
from cable_sim.fatigue import rainflow as rf


def _best_time(func, repeat):
    """Best wall time of ``repeat`` calls of ``func`` and its last result."""
    best, result = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = func()
        best = min(best, time.perf_counter() - start)
    return best, result


def _stream(x, chunk):
    """Push ``x`` in chunks of ``chunk`` samples, then read the cycles."""
    counter = StreamingRainflow()
    for start in range(0, x.size, chunk):
        counter.push(x[start : start + chunk])
    return counter.cycles()


def _package_extract(values):
    """All cycles from ``rainflow.extract_cycles`` as an (n, 3) array."""
    return np.array([c[:3] for c in rainflow.extract_cycles(values)]).reshape(-1, 3)


def run(kind, n, repeat):
    """Time every counter on one series and print a table; returns the speed-up."""
    rng = np.random.default_rng(0)
    steps = rng.standard_normal(n)
    x = np.cumsum(steps) if kind == "walk" else steps
    print(f"\n{n:,} samples, {'random walk' if kind == 'walk' else 'white noise'}:")

    rows = []
    t, ours = _best_time(lambda: count_cycles(x), repeat)
    rows.append(("cable_sim count_cycles (batch)", t))
    t, streamed = _best_time(lambda: _stream(x, 10_000), repeat)
    rows.append(("cable_sim StreamingRainflow, 10k chunks", t))
    assert np.array_equal(streamed, ours)

    values = x.tolist()  # the package's best case: a list of Python floats
    t_extract, theirs = _best_time(lambda: _package_extract(values), 1)
    rows.append(("rainflow 3.2.0 extract_cycles", t_extract))
    t_count, _ = _best_time(lambda: rainflow.count_cycles(values), 1)
    rows.append(("rainflow 3.2.0 count_cycles", t_count))
    assert np.array_equal(ours, theirs), "cycles differ from the rainflow package"

    n_ref = min(n, 1_000_000)  # the pure-Python reference is slow; time a prefix
    t_ref, ref = _best_time(
        lambda: rf._count_reversals_reference(rf.find_reversals(x[:n_ref])[0]), 1
    )
    assert np.array_equal(ref, count_cycles(x[:n_ref]))

    width = max(len(name) for name, _ in rows) + 2
    for name, t in rows:
        print(f"  {name:<{width}} {n / t / 1e6:8.2f} M samples/s  ({t:6.3f} s)")
    name = "reference (numpy + Python, fallback)"
    print(f"  {name:<{width}} {n_ref / t_ref / 1e6:8.2f} M samples/s"
          f"  ({t_ref:6.3f} s for {n_ref:,})")
    speed_batch = t_extract / rows[0][1]
    speed_stream = t_extract / rows[1][1]
    print(f"  speed-up over rainflow.extract_cycles: batch {speed_batch:.1f}x, "
          f"streaming {speed_stream:.1f}x  ({len(ours):,} cycles, identical)")
    return speed_batch, speed_stream


def live_overhead(n_pushes=100_000, n_channels=20):
    """Cost of one live push: one sample (scalar), and one row of ``n_channels`` samples."""
    rng = np.random.default_rng(1)
    single = np.cumsum(rng.standard_normal(n_pushes)).tolist()
    counter = StreamingRainflow()
    start = time.perf_counter()
    for v in single:
        counter.push(v)
    t_single = (time.perf_counter() - start) / n_pushes
    rows = np.cumsum(rng.standard_normal((n_pushes // 10, n_channels)), axis=0)
    multi = StreamingRainflow(n_channels=n_channels)
    start = time.perf_counter()
    for row in rows:
        multi.push(row)
    t_row = (time.perf_counter() - start) / len(rows)
    start = time.perf_counter()
    multi.cycles()
    t_read = time.perf_counter() - start
    print(f"\nlive use: push(scalar) {t_single * 1e6:.1f} us; push(row of {n_channels} channels) "
          f"{t_row * 1e6:.1f} us; cycles() of all channels after {len(rows):,} rows "
          f"{t_read * 1e3:.1f} ms")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000_000)
    parser.add_argument("--kind", choices=["walk", "noise", "both"], default="both")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    print(f"numba kernels: {'yes' if rf.HAVE_NUMBA else 'NO (pure numpy/Python fallback)'}")
    start = time.perf_counter()
    # long enough to load the compiled kernels (shorter counts run in Python until then)
    warm = np.cumsum(np.random.default_rng(2).standard_normal(rf_kernels.COMPILE_SAMPLES))
    count_cycles(warm)
    _stream(warm, 100)
    print(f"warm-up (numba compile or cache load): {time.perf_counter() - start:.2f} s, "
          "not timed below")

    kinds = ["walk", "noise"] if args.kind == "both" else [args.kind]
    speedups = [run(kind, args.samples, args.repeat) for kind in kinds]
    live_overhead()
    worst = min(min(s) for s in speedups)
    print(f"\nslowest speed-up over the rainflow package: {worst:.1f}x (bar: 10x) -> "
          f"{'PASS' if worst >= 10 else 'FAIL'}")


if __name__ == "__main__":
    main()
