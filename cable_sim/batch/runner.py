"""Running a batch: resolve every run, skip those already recorded, execute the rest on a
back-end, record each as it finishes, and rebuild the results."""

import os
import time
from dataclasses import dataclass
from pathlib import Path

from cable_sim.batch.backends import DaskBackend, PoolBackend
from cable_sim.batch.identity import resolve
from cable_sim.batch.manifest import Manifest, expand, load_manifest
from cable_sim.batch.results import write_results
from cable_sim.batch.store import FolderLock, load_record, make_record, save_record
from cable_sim.io.errors import InputError
from cable_sim.io.progress import Progress
from cable_sim.scene import load_scene


class RunsBar:
    """Progress of the batch in runs, with the failed count beside it."""

    def __init__(self, total, done, failed, enabled):
        self.done, self.failed = done, failed
        self.progress = Progress(total, "runs", "batch", enabled=enabled)
        self.progress.update(done, note=f"{failed} failed")

    def update(self, ok):
        """One more run finished (``ok`` False: it failed)."""
        self.done += 1
        self.failed += 0 if ok else 1
        self.progress.update(self.done, note=f"{self.failed} failed")

    def close(self):
        """The final line."""
        self.progress.close()


@dataclass
class BatchResult:
    """What ``run_batch`` did: the results (results.json's content) and session counts."""

    results: dict
    ran: int
    skipped: int

    @property
    def failed(self):
        """Number of failed runs."""
        return self.results["counts"]["failed"]


def run_batch(manifest, out, workers=None, scheduler=None, progress=True, save_every=10.0,
              read_samples=None):
    """Run a manifest's runs not yet finished in ``out``, then rebuild the results.

    Parameters
    ----------
    manifest : str or Path or Manifest
    out : str or Path
        Results folder; ``runs/<run_id>/summary.json`` of finished runs are kept.
    workers : int, optional
        Local processes (default ``os.cpu_count()``), or the LocalCluster's size.
    scheduler : str, optional
        ``tcp://host:port`` of a Dask scheduler, or ``local`` for a Dask LocalCluster;
        None runs a local process pool.
    save_every : float
        Rewrite results.csv/json at most this often (s) while runs finish.
    read_samples : callable, optional
        ``read_samples(path, topic)``: joint samples of a bag (the ROS node's reader).
    """
    m = manifest if isinstance(manifest, Manifest) else load_manifest(manifest)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: is a file, not a folder")
    load_scene(m.scene)  # a bad base scene is the manifest's error, not every run's
    with FolderLock(out):
        return _run_locked(m, out, workers, scheduler, progress, save_every, read_samples)


def _run_locked(m, out, workers, scheduler, progress, save_every, read_samples):
    bags = {}
    jobs = [resolve(m, spec, bags, read_samples) for spec in expand(m)]
    records = [None if j.error else load_record(out, j) for j in jobs]
    skipped = sum(r is not None for r in records)
    for i, j in enumerate(jobs):
        if j.error:  # resolving is cheap: done again each time, and recorded
            records[i] = make_record(j, {"status": "failed", "error": j.error})
            save_record(out, j, records[i])
    todo = {}  # run hash -> indices of the jobs it answers (equal runs are run once)
    for i, (j, r) in enumerate(zip(jobs, records)):
        if r is None:
            todo.setdefault(j.run_hash, []).append(i)
    bar = RunsBar(len(jobs), sum(r is not None for r in records),
                  sum(r is not None and r["batch"]["status"] != "ok" for r in records), progress)
    try:
        pending, attempt = todo, 1
        while pending:
            n = max(1, min(workers or os.cpu_count() or 1, len(pending)))
            backend = DaskBackend(scheduler, n) if scheduler else PoolBackend(n)
            pending = _execute(backend, m, out, jobs, records, pending, bar, save_every,
                               last=attempt == MAX_ATTEMPTS)
            attempt += 1
    finally:
        bar.close()
    res = write_results(out, m, jobs, records)
    return BatchResult(res, len(todo) + sum(1 for j in jobs if j.error), skipped)


#: Rounds of a run whose worker process died (killed, out of memory, a crash) before it
#: finished: the runs a dead worker took down with it are run again in a fresh pool.
MAX_ATTEMPTS = 3


def _execute(backend, m, out, jobs, records, todo, bar, save_every, last=True):
    """Submit the runs of ``todo``; record each as it finishes (and the results now and
    then).  Returns the runs to try again: those whose worker process died (unless
    ``last``, when they are recorded as failed, to retry in a later batch)."""
    finished = False
    again = {}
    try:
        futures = {}
        for h, idx in todo.items():
            task = {"scene": jobs[idx[0]].scene, "samples": jobs[idx[0]].samples}
            futures[backend.submit(task, h)] = h
        last_save = time.perf_counter()
        for fut in backend.as_completed(list(futures)):
            h = futures[fut]
            job = jobs[todo[h][0]]
            outcome = _outcome(fut)
            if outcome.get("worker_died") and not last:
                again[h] = todo[h]
                continue
            rec = make_record(job, outcome)
            save_record(out, job, rec)
            for i in todo[h]:
                records[i] = rec
                bar.update(rec["batch"]["status"] == "ok")
            if time.perf_counter() - last_save > save_every:
                write_results(out, m, jobs, records)
                last_save = time.perf_counter()
        finished = True
    finally:
        backend.close(cancel=not finished)
    return again


def _outcome(fut):
    """A future's result; an unexpected error becomes a failed run to retry next time (a
    dead worker process: ``worker_died``, run again in this batch)."""
    from concurrent.futures.process import BrokenProcessPool
    try:
        return fut.result()
    except BrokenProcessPool as exc:
        return {"status": "failed", "error": f"the worker process died before the run "
                f"finished ({exc}); {MAX_ATTEMPTS} attempts", "error_type": "WorkerDied",
                "retry": True, "worker_died": True}
    except Exception as exc:  # noqa: BLE001 - a worker's crash must not stop the batch
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "error_type": type(exc).__name__, "retry": True}
