"""The node's /diagnostics message, from the simulation thread's copy of the counters (the
executor never waits for the model), and a throttled log reminder of what was rejected."""

import time

from ros_node import diagnostics as rd

__all__ = ["REMINDER_PERIOD_S", "diagnostics_message"]

#: A throttled reminder of rejected samples at most this often, s.
REMINDER_PERIOD_S = 30.0


def diagnostics_message(node):
    """The /diagnostics message now: fatigue, solver and planned-trajectory statuses."""
    view = node.tick.view
    with node._cond:
        backlog = len(node._backlog)
        job = dict(node._job)
    with node._counter_lock:
        transport = {"received_samples": node._received, "dropped_samples": node._dropped,
                     "middleware_lost_samples": node._lost,
                     "callback_errors": node._callback_errors}
    counters, extra = node.tick.counters(view, transport, backlog)
    solver = rd.solver_status(counters, node._prev_counters, view["last_error"], extra)
    node._prev_counters = counters
    _remind(node, counters)
    fatigue = rd.fatigue_status(view["report"], node.cfg.warn_life_h,
                                node.cfg.error_life_h)
    look = rd.lookahead_status(job["state"], job["result"], job["error"])
    return rd.diagnostic_array(node.get_clock().now().to_msg(), [fatigue, solver, look])


def _remind(node, counters):
    counts, since = node._reminder
    if time.monotonic() - since < REMINDER_PERIOD_S:
        return
    grown = {k: n - counts.get(k, 0) for k, n in counters.items()
             if (k.startswith("rejected_") or k.startswith("restarts_"))
             and n > counts.get(k, 0)}
    if grown:
        node.get_logger().warning(
            f"in the last {time.monotonic() - since:.0f} s: "
            + ", ".join(f"{k} x{n:g}" for k, n in grown.items()) + " (see /diagnostics)")
    node._reminder = (dict(counters), time.monotonic())
