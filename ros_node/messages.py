"""The cable-sim node's plain messages, built from numbers (no rclpy, nothing spins).

Per-point arrays, the strain colour map, times, and a planned trajectory's samples; the
markers and clouds are in :mod:`ros_node.outputs`, the diagnostics in
:mod:`ros_node.diagnostics`. The tests check labels, sizes and colours without a ROS graph.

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
from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension

__all__ = [
    "point_array",
    "point_names",
    "stamp_seconds",
    "strain_colors",
    "time_msg",
    "trajectory_samples",
]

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
