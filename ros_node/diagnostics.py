"""The node's ``/diagnostics``: fatigue (with life alarms), solver and input health, and the
planned trajectory's look-ahead, as ``diagnostic_msgs/DiagnosticStatus`` values.

Levels: ``cable_sim: fatigue`` is STALE before the first sample, ERROR when the critical
point's remaining life is below ``error_life_h``, WARN below ``warn_life_h``, OK otherwise;
``cable_sim: solver`` is WARN when the cable restarted or samples were rejected or lost
since the previous report; ``cable_sim: planned trajectory`` is ERROR when the last plan
could not be simulated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

__all__ = ["FATIGUE_STATUS", "LOOKAHEAD_STATUS", "SOLVER_STATUS", "diagnostic_array",
           "fatigue_status", "lookahead_status", "solver_status"]

FATIGUE_STATUS = "cable_sim: fatigue"
SOLVER_STATUS = "cable_sim: solver"
LOOKAHEAD_STATUS = "cable_sim: planned trajectory"
HARDWARE_ID = "cable_sim"


def _kv(key: str, value: object) -> KeyValue:
    if isinstance(value, float):
        text = repr(value) if math.isfinite(value) else str(value)
    else:
        text = str(value)
    return KeyValue(key=key, value=text)


def fatigue_status(report: Mapping | None, warn_life_h: float = 0.0,
                   error_life_h: float = 0.0) -> DiagnosticStatus:
    """``cable_sim: fatigue``: predicted and remaining life, the critical point, alarms.

    Parameters
    ----------
    report : Mapping or None
        ``LiveSimulation.report()``; None before the first joint sample (level STALE).
    warn_life_h, error_life_h : float
        Remaining life (h) below which the level is WARN, ERROR (0: no alarm).

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        Values ``predicted_life_s``, ``predicted_life_h``, ``remaining_life_h``,
        ``critical_point``, ``method``, ``damage`` (critical point), ``operating_time_s``,
        ``idle_time_s``, then ``damage_<point>`` for every point.
    """
    st = DiagnosticStatus(name=FATIGUE_STATUS, hardware_id=HARDWARE_ID)
    if report is None:
        st.level = DiagnosticStatus.STALE
        st.message = "waiting for joint_states"
        return st
    m, crit = report["method"], report["critical_point"]
    names = list(report["point_names"])
    j = names.index(crit)
    life_s = float(report["predicted_life_s"])
    left_h = float(report["remaining_life_s"]) / 3600.0
    st.level = DiagnosticStatus.OK
    if math.isfinite(life_s):
        st.message = (f"critical point {crit}: predicted life {life_s / 3600:.4g} h, "
                      f"{left_h:.4g} h left ({m})")
    else:
        st.message = f"no damage yet ({m})"
    if error_life_h > 0 and left_h < error_life_h:
        st.level = DiagnosticStatus.ERROR
        st.message += f"; below error_life_h = {error_life_h:g} h"
    elif warn_life_h > 0 and left_h < warn_life_h:
        st.level = DiagnosticStatus.WARN
        st.message += f"; below warn_life_h = {warn_life_h:g} h"
    st.values = [
        _kv("predicted_life_s", life_s),
        _kv("predicted_life_h", life_s / 3600.0),
        _kv("remaining_life_h", left_h),
        _kv("critical_point", crit),
        _kv("method", m),
        _kv("damage", float(report["damage"][m][j])),
        _kv("operating_time_s", float(report["operating_time_s"])),
        _kv("idle_time_s", float(report["idle_time_s"])),
    ]
    st.values += [_kv(f"damage_{p}", float(report["damage"][m][i]))
                  for i, p in enumerate(names)]
    return st


def solver_status(counters: Mapping[str, float], previous: Mapping[str, float] | None,
                  last_error: str, extra: Mapping[str, object] | None = None
                  ) -> DiagnosticStatus:
    """``cable_sim: solver``: restarts, rejected and lost samples, speed and backlog.

    Parameters
    ----------
    counters : Mapping
        ``restarts_<kind>``, ``rejected_<kind>``, ``lost_samples``, ``dropped_samples`` and
        the like (counts since start); any that grew since ``previous`` makes the level
        WARN and is named in the message.
    previous : Mapping or None
        The counters at the previous report (None: compare with zero).
    last_error : str
        The last reason a sample was rejected or the cable restarted.
    extra : Mapping, optional
        More values (speed, latency, backlog), appended in order.
    """
    prev = previous or {}
    grown = {k: n - prev.get(k, 0) for k, n in counters.items() if n > prev.get(k, 0)}
    st = DiagnosticStatus(name=SOLVER_STATUS, hardware_id=HARDWARE_ID)
    if grown:
        st.level = DiagnosticStatus.WARN
        st.message = (f"since the last report: {', '.join(f'{k} {n:g}' for k, n in grown.items())}"
                      f"; last error: {last_error}")
    else:
        st.level = DiagnosticStatus.OK
        st.message = "ok"
    st.values = [_kv(k, v) for k, v in counters.items()]
    st.values.append(_kv("last_error", last_error))
    st.values += [_kv(k, v) for k, v in (extra or {}).items()]
    return st


def lookahead_status(state: str, result: Mapping | None = None,
                     error: str = "") -> DiagnosticStatus:
    """``cable_sim: planned trajectory``: the look-ahead life of the last joint_trajectory.

    Parameters
    ----------
    state : {"idle", "running", "done", "failed"}
    result : Mapping, optional
        The last finished job: ``points``, ``life_repeats`` (point -> method -> repeats),
        ``method``, ``critical_point``, ``cycle_time_s``.
    error : str, optional
        Why the last job failed (level ERROR).
    """
    st = DiagnosticStatus(name=LOOKAHEAD_STATUS, hardware_id=HARDWARE_ID)
    st.values = [_kv("state", state)]
    if state == "failed":
        st.level = DiagnosticStatus.ERROR
        st.message = f"last joint_trajectory rejected: {error}"
    else:
        st.level = DiagnosticStatus.OK
        st.message = {"idle": "no joint_trajectory received", "running": "computing"}.get(
            state, "done")
    if result is not None:
        m, crit = result["method"], result["critical_point"]
        life = result["life_repeats"]
        if state != "failed":
            st.message = (f"critical point {crit}: {life[crit][m]:.4g} repeats of "
                          f"{result['cycle_time_s']:g} s ({m})"
                          + (" (computing a newer one)" if state == "running" else ""))
        st.values += [_kv("critical_point", crit), _kv("method", m),
                      _kv("cycle_time_s", float(result["cycle_time_s"])),
                      _kv("predicted_life_repeats", float(life[crit][m]))]
        st.values += [_kv(f"life_repeats_{p}", float(life[p][m])) for p in result["points"]]
    return st


def diagnostic_array(stamp: Time, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """A ``diagnostic_msgs/DiagnosticArray`` of the given statuses."""
    msg = DiagnosticArray(status=list(statuses))
    msg.header.stamp = stamp
    return msg
