"""Joint trajectories in bags: reading joint samples, writing a trajectory as a bag."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ros_node.bag.msgdefs import JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE
from ros_node.bag.qos import DEFAULT_QOS, SENSOR_DATA_QOS
from ros_node.bag.reader import TopicInfo, list_topics, read_messages
from ros_node.bag.writer import BagWriter

__all__ = ["JointSamples", "read_joint_samples", "write_trajectory_bag"]

_NS = 1_000_000_000

@dataclass(frozen=True)
class JointSamples:
    """Joint positions sampled over time.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times in seconds relative to the first sample, shape ``(n,)``.
    names : list of str
        Joint names, ``n_joints`` of them; columns of the arrays follow them.
    positions : numpy.ndarray
        Joint positions in radians (metres for prismatic joints), shape
        ``(n, n_joints)``.
    velocities : numpy.ndarray or None
        Joint velocities, shape ``(n, n_joints)``, or None when not every
        sample carries them.
    """

    t: np.ndarray
    names: list[str]
    positions: np.ndarray
    velocities: np.ndarray | None


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def _resolve_topic(bag_path: str | os.PathLike, topic: str) -> TopicInfo:
    topics = list_topics(bag_path)
    present = ", ".join(f"{t.name} ({t.type_name})" for t in topics.values()) or "none"
    info = topics.get(topic) or topics.get("/" + topic.lstrip("/"))
    if info is None:
        raise ValueError(f"topic {topic!r} is not in bag {bag_path}; topics present: {present}")
    if info.type_name not in (JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE):
        raise ValueError(
            f"topic {topic!r} in bag {bag_path} has type {info.type_name}, not "
            f"{JOINT_STATE_TYPE} or {JOINT_TRAJECTORY_TYPE}; topics present: {present}"
        )
    return info


def _joint_state_samples(topic: str, records: list[tuple[int, Any]]) -> JointSamples:
    names = list(records[0][1].name)
    if not names:
        raise ValueError(f"first JointState on {topic!r} names no joints")
    n = len(records)
    positions = np.empty((n, len(names)))
    velocities: np.ndarray | None = np.empty((n, len(names)))
    stamps = np.empty(n, dtype=np.int64)
    logs = np.empty(n, dtype=np.int64)
    for i, (log_time, msg) in enumerate(records):
        msg_names = list(msg.name)
        if msg_names == names:
            order = slice(None)
        else:  # JointState does not fix the joint order; follow the first message's
            index = {name: k for k, name in enumerate(msg_names)}
            missing = [name for name in names if name not in index]
            if missing:
                raise ValueError(f"JointState {i} on {topic!r} lacks joints {missing}")
            order = [index[name] for name in names]
        if len(msg.position) != len(msg_names):
            raise ValueError(
                f"JointState {i} on {topic!r} has {len(msg.position)} positions "
                f"for {len(msg_names)} joints"
            )
        positions[i] = np.asarray(msg.position)[order]
        if velocities is not None and len(msg.velocity) == len(msg_names):
            velocities[i] = np.asarray(msg.velocity)[order]
        else:
            velocities = None
        stamps[i] = _stamp_ns(msg.header.stamp)
        logs[i] = log_time
    # One clock for the whole series: header stamps, unless some are unset
    times = stamps if np.all(stamps != 0) else logs
    return JointSamples((times - times[0]) / _NS, names, positions, velocities)


def _trajectory_samples(topic: str, msg: Any) -> JointSamples:
    names = list(msg.joint_names)
    points = list(msg.points)
    if not names or not points:
        raise ValueError(f"JointTrajectory on {topic!r} has no joints or no points")
    positions = np.empty((len(points), len(names)))
    velocities: np.ndarray | None = np.empty_like(positions)
    times = np.empty(len(points), dtype=np.int64)
    for i, point in enumerate(points):
        if len(point.positions) != len(names):
            raise ValueError(
                f"JointTrajectory point {i} on {topic!r} has {len(point.positions)} "
                f"positions for {len(names)} joints"
            )
        positions[i] = point.positions
        if velocities is not None and len(point.velocities) == len(names):
            velocities[i] = point.velocities
        else:
            velocities = None
        times[i] = _stamp_ns(point.time_from_start)
    return JointSamples((times - times[0]) / _NS, names, positions, velocities)


def read_joint_samples(bag_path: str | os.PathLike, topic: str) -> JointSamples:
    """Read joint positions over time from a JointState or JointTrajectory topic.

    For ``sensor_msgs/msg/JointState`` every message is one sample, timed by
    its header stamp; if any stamp is zero (unset) all samples are timed by
    their log (receive) time instead, so that one clock is used throughout.
    Joints are ordered as in the first message; later messages may list them
    in any order. For ``trajectory_msgs/msg/JointTrajectory`` the samples are
    the points of the last message on the topic (a controller replaces its
    trajectory with each new one), timed by ``time_from_start``.

    Parameters
    ----------
    bag_path : str or os.PathLike
        Bag directory or ``.mcap`` file.
    topic : str
        Topic name (the leading ``/`` may be omitted).

    Returns
    -------
    JointSamples
        Times relative to the first sample, in seconds; positions in radians.

    Raises
    ------
    FileNotFoundError
        If the bag does not exist.
    ValueError
        If the topic is missing or of another type (the message lists the
        topics present), has no messages, or its messages are inconsistent.
    """
    info = _resolve_topic(bag_path, topic)
    records = [(log, msg) for _, _, log, msg in read_messages(bag_path, [info.name])]
    if not records:
        raise ValueError(f"topic {info.name!r} in bag {bag_path} has no messages")
    if info.type_name == JOINT_STATE_TYPE:
        return _joint_state_samples(info.name, records)
    return _trajectory_samples(info.name, records[-1][1])


def _duration(seconds: float) -> tuple[int, int]:
    """``(sec, nanosec)`` of a time in seconds, rounded to the nanosecond."""
    sec, nanosec = divmod(int(round(seconds * _NS)), _NS)
    return sec, nanosec


def write_trajectory_bag(
    path: str | os.PathLike,
    t: Sequence[float] | np.ndarray,
    joint_names: Sequence[str],
    positions: Sequence[Sequence[float]] | np.ndarray,
    velocities: Sequence[Sequence[float]] | np.ndarray | None = None,
    kind: str = "joint_trajectory",
    topic: str | None = None,
) -> Path:
    """Write a bag holding a joint trajectory given as arrays.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory to create (must not exist, or be empty).
    t : array_like
        Sample times in seconds, shape ``(n,)``, finite, non-negative and
        strictly increasing.
    joint_names : sequence of str
        ``n_joints`` joint names.
    positions : array_like
        Joint positions in radians, shape ``(n, n_joints)``.
    velocities : array_like, optional
        Joint velocities, shape ``(n, n_joints)``.
    kind : {"joint_trajectory", "joint_states"}, optional
        ``"joint_trajectory"``: one ``trajectory_msgs/msg/JointTrajectory``
        (header stamp 0, i.e. start on receipt) whose points have
        ``time_from_start = t``, on ``/joint_trajectory`` with reliable QoS.
        ``"joint_states"``: one ``sensor_msgs/msg/JointState`` per sample with
        header stamp and log time ``t``, on ``/joint_states`` with sensor-data
        QoS.
    topic : str, optional
        Topic name instead of the default one.

    Returns
    -------
    pathlib.Path
        The bag directory.

    Raises
    ------
    ValueError
        If the arrays' shapes or times are inconsistent, or ``kind`` is unknown.
    """
    times = np.asarray(t, dtype=float)
    pos = np.asarray(positions, dtype=float)
    names = [str(n) for n in joint_names]
    if times.ndim != 1 or times.size == 0:
        raise ValueError(f"t must be a non-empty 1-D array, got shape {times.shape}")
    if pos.shape != (times.size, len(names)):
        raise ValueError(f"positions must have shape {(times.size, len(names))}, got {pos.shape}")
    vel = None
    if velocities is not None:
        vel = np.asarray(velocities, dtype=float)
        if vel.shape != pos.shape:
            raise ValueError(f"velocities must have shape {pos.shape}, got {vel.shape}")
    if not np.all(np.isfinite(times)) or times[0] < 0 or np.any(np.diff(times) <= 0):
        raise ValueError("t must be finite, non-negative and strictly increasing")
    if len(set(names)) != len(names) or not all(names):
        raise ValueError("joint names must be unique and non-empty")
    if not (np.all(np.isfinite(pos)) and (vel is None or np.all(np.isfinite(vel)))):
        raise ValueError("positions and velocities must be finite")

    if kind == "joint_trajectory":
        from builtin_interfaces.msg import Duration
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        msg = JointTrajectory(joint_names=names)
        for i, ti in enumerate(times):
            sec, nanosec = _duration(ti)
            point = JointTrajectoryPoint(
                positions=pos[i].tolist(),
                time_from_start=Duration(sec=sec, nanosec=nanosec),
            )
            if vel is not None:
                point.velocities = vel[i].tolist()
            msg.points.append(point)
        name = topic or "/joint_trajectory"
        with BagWriter(path) as bag:
            bag.add_topic(name, JOINT_TRAJECTORY_TYPE, DEFAULT_QOS)
            bag.write(name, msg, log_time_ns=0)
    elif kind == "joint_states":
        from builtin_interfaces.msg import Time
        from sensor_msgs.msg import JointState

        name = topic or "/joint_states"
        with BagWriter(path) as bag:
            bag.add_topic(name, JOINT_STATE_TYPE, SENSOR_DATA_QOS)
            for i, ti in enumerate(times):
                sec, nanosec = _duration(ti)
                msg = JointState(name=names, position=pos[i].tolist())
                msg.header.stamp = Time(sec=sec, nanosec=nanosec)
                if vel is not None:
                    msg.velocity = vel[i].tolist()
                bag.write(name, msg, log_time_ns=sec * _NS + nanosec)
    else:
        raise ValueError(f"kind must be 'joint_trajectory' or 'joint_states', got {kind!r}")
    return Path(path)
