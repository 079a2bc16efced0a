"""The cable-sim node's ROS messages, built from plain numbers (no rclpy, nothing spins).

Every function here turns :class:`cable_sim.runs.live.LiveSimulation` outputs (numpy arrays,
the ``report()`` dict, ``health`` counters) into message objects, or a received message
into plain numbers, so the tests check labels, sizes and colours without a ROS graph.

Per-point arrays are ``std_msgs/msg/Float64MultiArray``: a standard type that every ROS tool
(``ros2 topic echo``, rqt_plot, PlotJuggler, Foxglove, rosbags) reads without our message
package, labelled: ``layout.dim[0].label`` holds the comma-separated point names, ``size``
and ``stride`` the number of points ``P``, so ``data[j]`` belongs to the ``j``-th name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

__all__ = [
    "FATIGUE_STATUS",
    "LOOKAHEAD_STATUS",
    "SOLVER_STATUS",
    "cable_markers",
    "diagnostic_array",
    "fatigue_status",
    "lookahead_status",
    "point_array",
    "point_names",
    "solver_status",
    "stamp_seconds",
    "strain_colors",
    "time_msg",
    "trajectory_samples",
]

FATIGUE_STATUS = "cable_sim: fatigue"
SOLVER_STATUS = "cable_sim: solver"
LOOKAHEAD_STATUS = "cable_sim: planned trajectory"
HARDWARE_ID = "cable_sim"
_NS = 1_000_000_000


# --------------------------------------------------------------------------
# time
# --------------------------------------------------------------------------


def stamp_seconds(stamp: Time) -> float | None:
    """Seconds of a ``builtin_interfaces/Time``; None for the unset stamp (0 s, 0 ns)."""
    if stamp.sec == 0 and stamp.nanosec == 0:
        return None
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(seconds: float) -> Time:
    """``builtin_interfaces/Time`` of a time in seconds, rounded to the nanosecond."""
    sec, nanosec = divmod(int(round(seconds * _NS)), _NS)
    return Time(sec=sec, nanosec=nanosec)


# --------------------------------------------------------------------------
# per-point arrays
# --------------------------------------------------------------------------


def point_array(values: Sequence[float] | np.ndarray, names: Sequence[str]) -> Float64MultiArray:
    """A labelled ``Float64MultiArray`` of one value per point of interest.

    Parameters
    ----------
    values : array_like, shape (P,)
        One number per point.
    names : sequence of str, length P
        Point names (no commas: they are joined by commas in the label).

    Returns
    -------
    std_msgs.msg.Float64MultiArray
        ``layout.dim[0] = (label="name1,name2,...", size=P, stride=P)``,
        ``data_offset = 0``.

    Raises
    ------
    ValueError
        If the lengths differ or a name contains a comma.
    """
    data = np.asarray(values, dtype=float).reshape(-1)
    names = [str(n) for n in names]
    if data.size != len(names):
        raise ValueError(f"{data.size} values for {len(names)} point names")
    if any("," in n for n in names):
        raise ValueError(f"point names must not contain commas: {names}")
    msg = Float64MultiArray(data=data.tolist())
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names),
                                          stride=len(names))]
    return msg


def point_names(msg: Float64MultiArray) -> list[str]:
    """The point names of a :func:`point_array` message (its first dimension's label)."""
    if not msg.layout.dim or not msg.layout.dim[0].label:
        return []
    return msg.layout.dim[0].label.split(",")


# --------------------------------------------------------------------------
# markers
# --------------------------------------------------------------------------


def strain_colors(values: Sequence[float] | np.ndarray, scale: float) -> list[ColorRGBA]:
    """Blue-white-red colours of signed strains on a scale symmetric about zero.

    ``u = clip(value / scale, -1, 1)``; ``u = -1`` (compression of ``scale`` or more) is
    pure blue (0, 0, 1), ``u = 0`` white (1, 1, 1), ``u = +1`` (tension) pure red
    (1, 0, 0), linear in between; a non-finite value is grey (0.5, 0.5, 0.5). Alpha is 1.

    Parameters
    ----------
    values : array_like, shape (n,)
        Strains (1).
    scale : float
        The strain drawn fully saturated; must be > 0.

    Returns
    -------
    list of std_msgs.msg.ColorRGBA
        ``n`` colours.
    """
    if not scale > 0:
        raise ValueError(f"colour scale must be > 0, got {scale}")
    colors = []
    for v in np.asarray(values, dtype=float).reshape(-1):
        if not math.isfinite(v):
            colors.append(ColorRGBA(r=0.5, g=0.5, b=0.5, a=1.0))
            continue
        u = min(max(v / scale, -1.0), 1.0)
        if u >= 0:
            colors.append(ColorRGBA(r=1.0, g=1.0 - u, b=1.0 - u, a=1.0))
        else:
            colors.append(ColorRGBA(r=1.0 + u, g=1.0 + u, b=1.0, a=1.0))
    return colors


def _points(xyz: np.ndarray) -> list[Point]:
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(xyz, float)]


def cable_markers(stamp: Time, shape: np.ndarray, shape_strain: np.ndarray,
                  poi_xyz: np.ndarray | None, poi_strain: np.ndarray | None, scale: float,
                  width: float, frame_id: str = "world") -> MarkerArray:
    """The cable as a coloured line strip and the points of interest as spheres.

    Parameters
    ----------
    stamp : builtin_interfaces.msg.Time
        Header stamp (the simulation time the shape belongs to).
    shape : ndarray, shape (k, 3)
        Centre-line points, world frame, m.
    shape_strain : ndarray, shape (k,)
        Strain that colours each centre-line point (see :func:`strain_colors`).
    poi_xyz : ndarray, shape (P, 3), or None
        Points of interest, world frame, m; None leaves the spheres out.
    poi_strain : ndarray, shape (P,), or None
        Their strains.
    scale : float
        Colour scale (> 0), the same for both markers.
    width : float
        Line width, m (the sphere diameter is 0.6 times it).
    frame_id : str, optional
        Frame of the coordinates.

    Returns
    -------
    visualization_msgs.msg.MarkerArray
        A ``LINE_STRIP`` (ns ``"cable"``, id 0) and, with ``poi_xyz``, a ``SPHERE_LIST``
        (ns ``"poi"``, id 0); both ``ADD``, identity pose, per-point colours.
    """
    shape = np.asarray(shape, float)
    if len(shape_strain) != len(shape):
        raise ValueError(f"{len(shape_strain)} strains for {len(shape)} centre-line points")
    line = Marker(ns="cable", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.header.stamp = stamp
    line.header.frame_id = frame_id
    line.pose.orientation.w = 1.0
    line.scale.x = float(width)
    line.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
    line.points = _points(shape)
    line.colors = strain_colors(shape_strain, scale)
    markers = [line]
    if poi_xyz is not None:
        poi = Marker(ns="poi", id=0, type=Marker.SPHERE_LIST, action=Marker.ADD)
        poi.header.stamp = stamp
        poi.header.frame_id = frame_id
        poi.pose.orientation.w = 1.0
        d = 0.6 * float(width)
        poi.scale.x = poi.scale.y = poi.scale.z = d
        poi.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
        poi.points = _points(poi_xyz)
        poi.colors = strain_colors(poi_strain, scale)
        markers.append(poi)
    return MarkerArray(markers=markers)


# --------------------------------------------------------------------------
# diagnostics
# --------------------------------------------------------------------------


def _kv(key: str, value: object) -> KeyValue:
    if isinstance(value, float):
        text = repr(value) if math.isfinite(value) else str(value)
    else:
        text = str(value)
    return KeyValue(key=key, value=text)


def fatigue_status(report: Mapping | None) -> DiagnosticStatus:
    """``cable_sim: fatigue``: predicted life and the critical point so far.

    Parameters
    ----------
    report : Mapping or None
        ``LiveSimulation.report()`` (plus ``operating_time_s``); None before the first
        joint sample (level STALE).

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        Values ``predicted_life_s``, ``predicted_life_h``, ``critical_point``, ``method``,
        ``damage`` (critical point, first method) and ``operating_time_s``.
    """
    st = DiagnosticStatus(name=FATIGUE_STATUS, hardware_id=HARDWARE_ID)
    if report is None:
        st.level = DiagnosticStatus.STALE
        st.message = "waiting for joint_states"
        return st
    m, crit = report["method"], report["critical_point"]
    j = list(report["point_names"]).index(crit)
    life_s = float(report["predicted_life_s"])
    st.level = DiagnosticStatus.OK
    st.message = (f"critical point {crit}: predicted life {life_s / 3600:.4g} h ({m})"
                  if math.isfinite(life_s) else f"no damage yet ({m})")
    st.values = [
        _kv("predicted_life_s", life_s),
        _kv("predicted_life_h", life_s / 3600.0),
        _kv("critical_point", crit),
        _kv("method", m),
        _kv("damage", float(report["damage"][m][j])),
        _kv("operating_time_s", float(report.get("operating_time_s", float("nan")))),
    ]
    return st


def solver_status(rejected: Mapping[str, int], restarts: int, steps: int,
                  realtime_factor: float, last_error: str,
                  previous: tuple[Mapping[str, int], int] | None = None,
                  extra: Mapping[str, object] | None = None) -> DiagnosticStatus:
    """``cable_sim: solver``: real-time factor, steps, restarts and rejected samples.

    Parameters
    ----------
    rejected : Mapping of str to int
        ``LiveSimulation.health.rejected`` (counters since start).
    restarts, steps : int
        ``health.restarts``, ``health.steps``.
    realtime_factor : float
        Simulated seconds per wall second of stepping.
    last_error : str
        The last reason a sample was rejected or the cable restarted.
    previous : tuple (rejected, restarts), optional
        The counters at the previous report; the level is WARN when any counter grew since
        then (OK otherwise, and when None only if all are zero).
    extra : Mapping, optional
        More values (e.g. the node's backlog), appended in order.

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        Values ``realtime_factor``, ``steps``, ``restarts``, ``rejected_<kind>`` for every
        counter, ``last_error``, then ``extra``.
    """
    prev_rej, prev_restarts = previous if previous is not None else ({}, 0)
    grown = {k: n - prev_rej.get(k, 0) for k, n in rejected.items() if n > prev_rej.get(k, 0)}
    restarted = restarts - prev_restarts
    st = DiagnosticStatus(name=SOLVER_STATUS, hardware_id=HARDWARE_ID)
    if grown or restarted > 0:
        st.level = DiagnosticStatus.WARN
        parts = [f"{k} {n}" for k, n in grown.items()]
        if restarted > 0:
            parts.append(f"restarts {restarted}")
        st.message = f"since the last report: {', '.join(parts)}; last error: {last_error}"
    else:
        st.level = DiagnosticStatus.OK
        st.message = "ok"
    st.values = [_kv("realtime_factor", float(realtime_factor)), _kv("steps", int(steps)),
                 _kv("restarts", int(restarts))]
    st.values += [_kv(f"rejected_{k}", int(n)) for k, n in rejected.items()]
    st.values.append(_kv("last_error", last_error))
    st.values += [_kv(k, v) for k, v in (extra or {}).items()]
    return st


def lookahead_status(state: str, result: Mapping | None = None,
                     error: str = "") -> DiagnosticStatus:
    """``cable_sim: planned trajectory``: the look-ahead life of the last joint_trajectory.

    Parameters
    ----------
    state : {"idle", "running", "done", "failed"}
        Where the look-ahead is.
    result : Mapping, optional
        The last finished job: ``points``, ``life_repeats`` (point -> method -> repeats),
        ``method``, ``critical_point``, ``cycle_time_s``.
    error : str, optional
        Why the last job failed (level ERROR).

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        Values ``state``, then with a result ``critical_point``, ``method``,
        ``cycle_time_s``, ``predicted_life_repeats`` and ``life_repeats_<point>``.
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


# --------------------------------------------------------------------------
# input
# --------------------------------------------------------------------------


def trajectory_samples(msg, joint_map: Mapping[str, str] | None = None):
    """Joint samples of a ``trajectory_msgs/JointTrajectory`` for ``run_job``.

    Parameters
    ----------
    msg : trajectory_msgs.msg.JointTrajectory
        The planned motion; point times are ``time_from_start``.
    joint_map : Mapping of str to str, optional
        Robot joint name -> scene joint name.

    Returns
    -------
    tuple
        ``(t (n,), names, positions (n, J), velocities (n, J) or None)``; velocities only
        when every point has one per joint. Consistency (lengths, increasing times,
        known joints) is left to ``run_job``'s validation, which names the sample.
    """
    joint_map = joint_map or {}
    names = [joint_map.get(n, n) for n in msg.joint_names]
    pts = list(msg.points)
    t = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in pts])
    if any(len(p.positions) != len(names) for p in pts):
        bad = next(i for i, p in enumerate(pts) if len(p.positions) != len(names))
        raise ValueError(f"joint_trajectory point {bad} has {len(pts[bad].positions)} "
                         f"positions for {len(names)} joints")
    pos = np.array([list(p.positions) for p in pts], dtype=float).reshape(len(pts), len(names))
    vel = None
    if pts and all(len(p.velocities) == len(names) for p in pts):
        vel = np.array([list(p.velocities) for p in pts], dtype=float)
    return t, names, pos, vel
