"""The batch folder's per-run records (``runs/<run_id>/summary.json``), written atomically."""

import json
from pathlib import Path

import cable_sim
from cable_sim.io.jsonio import write_atomic


def record_path(out, job):
    """``out/runs/<run_id>/summary.json``."""
    return Path(out) / "runs" / job.run_id / "summary.json"


def load_record(out, job):
    """A finished run's record from an earlier batch, or None (absent, other run, retry)."""
    try:
        rec = json.loads(record_path(out, job).read_text())
    except (OSError, ValueError):
        return None
    meta = rec.get("batch", {})
    if meta.get("hash") != job.run_hash or meta.get("retry"):
        return None
    return rec


def save_record(out, job, record):
    """Write a run's record atomically (its folder made first)."""
    path = record_path(out, job)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, json.dumps(record, indent=2) + "\n")


def make_record(job, result):
    """The ``summary.json`` of a run: the run_job summary and a ``batch`` entry."""
    meta = {"run_id": job.run_id, "hash": job.run_hash, "status": result["status"],
            "error": result.get("error"), "error_type": result.get("error_type"),
            "retry": bool(result.get("retry", False)),
            "wall_time_s": result.get("wall_time_s"), "cable_sim": cable_sim.__version__,
            "overrides": [list(kv) for kv in job.spec.overrides],
            "trajectory": job.spec.trajectory}
    return {"batch": meta, **result.get("summary", {})}
