"""A planned trajectory's life: its samples to the look-ahead worker, the result latched.

The message's points become ``run_job`` samples (``ros_node.messages.trajectory_samples``);
the job runs in the node's worker process; the life per point (repeats of the plan, first
mean-stress method) is published on ``cable/predicted_life`` (latched: a subscriber that
comes later gets the last one) and reported in /diagnostics.
"""

import time

from cable_sim.solvers.errors import SolverError
from ros_node import messages as rm

__all__ = ["lookahead_loop", "lookahead_message"]


def lookahead_loop(node):
    """The node's look-ahead thread: the newest waiting plan, one at a time."""
    while True:
        with node._cond:
            node._cond.wait_for(lambda: node._job["pending"] is not None or node._stop,
                                timeout=0.5)
            if node._stop:
                return
            msg, node._job["pending"] = node._job["pending"], None
            if msg is None:
                continue
            node._job["state"] = "running"
        node.run_lookahead(msg)


def lookahead_message(node, msg):
    """Run the look-ahead of ``msg`` for ``node``; returns the published message or None."""
    log = node.get_logger()
    names, method = node.point_names, node.method
    try:
        samples = rm.trajectory_samples(msg, node.joint_map)
        t0 = time.perf_counter()
        s = node.lookahead.run(samples)
    except (ValueError, SolverError) as exc:  # TrajectoryError, SceneError included
        with node._cond:
            node._job.update(state="failed", error=str(exc))
        log.warning(f"joint_trajectory: no life prediction: {exc}")
        return None
    except Exception as exc:  # noqa: BLE001 - a worker that died, an unexpected error
        with node._cond:
            node._job.update(state="failed", error=f"unexpected: {exc}")
        node._unexpected("look-ahead", exc)
        return None
    life = s["life_repeats"]
    result = {"points": names, "life_repeats": life, "method": method,
              "critical_point": s["critical_point"], "cycle_time_s": s["cycle_time_s"]}
    out = rm.point_array([life[p][method] for p in names], names)
    node.publish("predicted_life", out)
    with node._cond:
        node._job.update(state="running" if node._job["pending"] is not None else "done",
                         result=result, error="")
    crit = s["critical_point"]
    log.info(f"joint_trajectory: critical point {crit}, {life[crit][method]:.4g} repeats of "
             f"{s['cycle_time_s']:g} s ({method}); {time.perf_counter() - t0:.1f} s to compute")
    return out
