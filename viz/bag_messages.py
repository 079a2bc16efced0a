"""The node's messages as viz keeps them: when each happened, and the decoded content of a
MarkerArray and of a Float64MultiArray.

:mod:`viz.from_bag` reads the bag and states the contract these follow (its docstring's
"Markers of ``cable/markers``").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Markers", "NS", "Shape", "When", "array_values", "decode_markers", "stamp_ns", "when_of"]

#: Nanoseconds a second.
NS = 1_000_000_000
# visualization_msgs/msg/Marker constants
CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST, SPHERE_LIST, POINTS, MESH_RESOURCE, ADD = 1, 2, 3, 4, 5, 7, 8, 10, 0


@dataclass(frozen=True)
class When:
    """When a message happened: its topic, header stamp (0 if none) and log time, in ns."""

    topic: str
    stamp_ns: int
    log_ns: int


@dataclass
class Shape:
    """A ``robot`` marker: one link shape, in its pose."""

    key: str
    type: int
    pose: np.ndarray  # (4, 4) world
    scale: np.ndarray  # (3,)
    color: np.ndarray  # (4,) in [0, 1]
    mesh: str = ""
    points: np.ndarray | None = None  # (m, 3) in the pose's frame, line markers


@dataclass
class Markers:
    """One MarkerArray message: the cable's centre line, the points of interest, the robot's shapes."""

    when: When
    cable: tuple | None = None  # (points (m, 3), point colours (m, 4) uint8, diameter)
    poi: tuple | None = None  # (points (p, 3), labels or None)
    robot: list[Shape] = field(default_factory=list)


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces Time or Duration in ns."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


def when_of(topic: str, header: Any, log_time_ns: int) -> When:
    """When a message on ``topic`` happened, from its header (None: stamp 0) and log time."""
    stamp = stamp_ns(header.stamp) if header is not None else 0
    return When(topic, stamp, int(log_time_ns))


def array_values(msg: Any) -> tuple[list[str], list[float]]:
    """Point names (``layout.dim[0].label``, comma separated) and values of a Float64MultiArray."""
    values = [float(v) for v in msg.data[int(msg.layout.data_offset) :]]
    label = msg.layout.dim[0].label if msg.layout.dim else ""
    names = [s.strip() for s in label.split(",")] if label else []
    if len(names) != len(values) or not all(names):
        # without usable names the values still plot, by index
        names = [f"p{i}" for i in range(len(values))]
    return names, values


def _pose(pose: Any) -> np.ndarray:
    """4 x 4 transform of a geometry_msgs/Pose (an all-zero quaternion is the identity)."""
    q = pose.orientation
    w, x, y, z = float(q.w), float(q.x), float(q.y), float(q.z)
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    T = np.eye(4)
    if norm > 0:
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        T[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    T[:3, 3] = [pose.position.x, pose.position.y, pose.position.z]
    return T


def _rgba(color: Any) -> np.ndarray:
    return np.rint(np.clip([color.r, color.g, color.b, color.a], 0.0, 1.0) * 255).astype(np.uint8)


def _marker_points(marker: Any) -> tuple[np.ndarray, np.ndarray]:
    """Points in the marker's header frame (its pose applied) and per-point RGBA colours."""
    points = np.array([(p.x, p.y, p.z) for p in marker.points], dtype=float).reshape(-1, 3)
    T = _pose(marker.pose)
    points = points @ T[:3, :3].T + T[:3, 3]
    if len(marker.colors) == len(points) and len(points):
        colors = np.array([_rgba(c) for c in marker.colors], dtype=np.uint8)
    else:
        colors = np.tile(_rgba(marker.color), (len(points), 1))
    return points, colors


def _mesh_path(resource: str) -> str:
    if resource.startswith("file://"):
        from urllib.parse import unquote, urlparse

        return unquote(urlparse(resource).path)
    return resource


def decode_markers(topic: str, msg: Any, log_time: int, frames_seen: set[str]) -> Markers | None:
    """The ``ADD`` markers of a MarkerArray by namespace, or None if it has none of ours.

    Frame ids other than ``world`` (or empty) are added to ``frames_seen``.
    """
    markers = [m for m in msg.markers if m.action == ADD]
    if not markers:
        return None
    entry = Markers(when_of(topic, markers[0].header, log_time))
    for marker in markers:
        if marker.header.frame_id not in ("", "world"):
            frames_seen.add(marker.header.frame_id)
        if marker.ns == "cable" and marker.type == LINE_STRIP and len(marker.points) >= 2:
            points, colors = _marker_points(marker)
            entry.cable = (points, colors, float(marker.scale.x))
        elif marker.ns == "poi" and marker.type in (SPHERE_LIST, POINTS):
            points, _ = _marker_points(marker)
            labels = [s.strip() for s in marker.text.split(",")] if marker.text else []
            entry.poi = (points, labels if len(labels) == len(points) else None)
        elif marker.ns == "robot":
            key = marker.text.strip() or f"id{marker.id}"
            if marker.text.strip():
                key = f"{key}/id{marker.id}"
            points = None
            if marker.type in (LINE_LIST, LINE_STRIP):
                points = np.array([(p.x, p.y, p.z) for p in marker.points], dtype=float).reshape(-1, 3)
            entry.robot.append(Shape(key, int(marker.type), _pose(marker.pose),
                                     np.array([marker.scale.x, marker.scale.y, marker.scale.z], dtype=float),
                                     np.clip([marker.color.r, marker.color.g, marker.color.b, marker.color.a], 0, 1),
                                     _mesh_path(marker.mesh_resource), points))
    return entry if entry.cable or entry.poi or entry.robot else None

