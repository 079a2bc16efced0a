"""``cable-sim batch``: many runs of one scene from a manifest, in parallel and resumable."""

import os
import sys
from pathlib import Path

from cable_sim.cli.common import bag_samples
from cable_sim.io.errors import InputError
from cable_sim.io.jsonio import dumps


def add_batch_args(p):
    """The arguments of ``cable-sim batch`` on an argparse (sub)parser."""
    p.add_argument("manifest", type=Path, help="batch manifest (TOML): base scene, fixed "
                   "overrides, [sweep] lists, [[runs]]")
    p.add_argument("--workers", type=int, default=os.cpu_count(), metavar="N",
                   help="parallel local processes, or the size of --scheduler local "
                   "(default: the number of CPUs, %(default)s here)")
    p.add_argument("--out", type=Path, metavar="DIR", help="results folder: results.csv, "
                   "results.json, runs/<run_id>/summary.json; finished runs in it are not "
                   "run again (default: ./batch-<manifest name>)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed "
                   "cluster: tcp://host:port of its scheduler, or 'local' for a LocalCluster "
                   "of --workers processes (default: a local process pool)")
    p.add_argument("--json", action="store_true", help="print results.json (and this "
                   "session's counts) on stdout instead of the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    return p


def cmd_batch(args):
    """``cable-sim batch`` from parsed arguments; exit status 0, 1 (a run failed), 2."""
    from cable_sim.batch.results import format_ranking
    from cable_sim.batch.runner import run_batch
    if args.workers is not None and args.workers < 1:
        print("cable-sim batch: error: --workers must be >= 1", file=sys.stderr)
        return 2
    out = args.out or Path(f"batch-{args.manifest.stem}")
    try:
        res = run_batch(args.manifest, out, args.workers, args.scheduler,
                        progress=not args.quiet, read_samples=bag_samples)
    except InputError as exc:
        print(f"cable-sim batch: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cable-sim batch: interrupted; finished runs are kept, run again to resume",
              file=sys.stderr)
        return 130
    if args.json:
        print(dumps({**res.results, "session": {"ran": res.ran, "skipped": res.skipped,
                                                "out": str(out)}}))
    else:
        c = res.results["counts"]
        print(f"{c['runs']} runs: {c['ok']} ok, {c['failed']} failed ({res.ran} ran now, "
              f"{res.skipped} finished before) -> {out}")
        table = format_ranking(res.results)
        if table:
            print(table)
    return 1 if res.failed else 0
