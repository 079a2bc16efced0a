"""The batch folder's per-run records (``runs/<run_id>/summary.json``), written atomically,
and the folder's lock.

A record carries the run's identity hash and a SHA-256 digest of its result (the summary
without the ``batch`` entry's digest), so an earlier batch's record is reused only when
it is this run's and unchanged since it was written: a record edited by hand, replaced by
something that is not a record (``[]``, ``{"batch": null}``, a folder) or unreadable is
run again.
"""

import hashlib
import json
import os
from pathlib import Path

import cable_sim
from cable_sim.io.errors import InputError
from cable_sim.io.jsonio import write_atomic


def record_path(out, job):
    """``out/runs/<run_id>/summary.json``."""
    return Path(out) / "runs" / job.run_id / "summary.json"


def result_digest(record):
    """SHA-256 of a record's content other than its own digest (canonical JSON)."""
    body = dict(record)
    body["batch"] = {k: v for k, v in record["batch"].items() if k != "digest"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def load_record(out, job):
    """A finished run's record from an earlier batch, or None (absent, unreadable, not a
    record, another run, edited since written, or a crash to retry)."""
    try:
        rec = json.loads(record_path(out, job).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or not isinstance(rec.get("batch"), dict):
        return None
    meta = rec["batch"]
    if meta.get("hash") != job.run_hash or meta.get("retry"):
        return None
    if meta.get("digest") != result_digest(rec):
        return None
    return rec


def save_record(out, job, record):
    """Write a run's record atomically (its folder made first; a file or folder in the
    way is replaced)."""
    path = record_path(out, job)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_dir():
        import shutil
        shutil.rmtree(path)
    write_atomic(path, json.dumps(record, indent=2) + "\n")


def make_record(job, result):
    """The ``summary.json`` of a run: the run_job summary and a ``batch`` entry."""
    meta = {"run_id": job.run_id, "hash": job.run_hash, "status": result["status"],
            "error": result.get("error"), "error_type": result.get("error_type"),
            "retry": bool(result.get("retry", False)),
            "wall_time_s": result.get("wall_time_s"), "cable_sim": cable_sim.__version__,
            "overrides": [list(kv) for kv in job.spec.overrides],
            "trajectory": job.spec.trajectory}
    rec = {"batch": meta, **result.get("summary", {})}
    # the digest of the record as it is read back (JSON round trip: tuples become lists)
    rec = json.loads(json.dumps(rec))
    rec["batch"]["digest"] = result_digest(rec)
    return rec


class FolderLock:
    """An exclusive lock on a batch folder (``DIR/.lock``, ``flock``): a second batch on
    the same folder stops at once with an error naming the holder, instead of running
    every run again beside the first."""

    def __init__(self, out):
        self.path = Path(out) / ".lock"
        self._fd = None

    def __enter__(self):
        import fcntl
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise InputError(f"--out {self.path.parent}: cannot write in this folder "
                             f"({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 100).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise InputError(f"{self.path.parent}: another cable-sim batch is running into "
                             f"this folder ({holder}); wait for it (its finished runs are then "
                             "skipped) or choose another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()}".encode())
        self._fd = fd
        return self

    def __exit__(self, *exc):
        import fcntl
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
        return False
