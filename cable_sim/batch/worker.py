"""The function every back-end executes: one resolved run with ``run_job``."""

import json
import time

from cable_sim.io.jsonio import dumps
from cable_sim.io.errors import InputError
from cable_sim.runs.job import run_job
from cable_sim.solvers.errors import SolverError

#: Errors that are a property of the run: re-running gives the same failure.
RUN_ERRORS = (InputError, SolverError)


def execute_run(task):
    """Run one resolved scene with ``run_job``: the function every back-end executes.

    Parameters
    ----------
    task : dict
        ``scene`` (a loaded ``Scene``) and ``samples`` (trajectory samples or None).

    Returns
    -------
    dict
        ``status`` ("ok" or "failed"), ``summary`` (the JSON form of the ``run_job``
        summary, as ``cable-sim life --json`` prints it) or ``error`` and ``error_type``,
        and ``wall_time_s``.  Errors other than scene, trajectory and solver errors
        propagate (the batch records them as failures to retry).
    """
    t0 = time.perf_counter()
    try:
        job = run_job(task["scene"], life=True, trajectory_samples=task["samples"])
    except RUN_ERRORS as exc:
        return {"status": "failed", "error": str(exc), "error_type": type(exc).__name__,
                "wall_time_s": time.perf_counter() - t0}
    return {"status": "ok", "summary": json.loads(dumps(job.summary)),
            "wall_time_s": time.perf_counter() - t0}
