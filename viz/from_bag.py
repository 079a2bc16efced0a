"""A bag recorded by the cable-sim ROS node, read and logged to Rerun.

A bag is a rosbag2 directory (``metadata.yaml`` and ``*.mcap``) or a bare ``.mcap`` file,
with ``ros2msg`` schemas and CDR messages, read with ``mcap`` and ``mcap_ros2``'s decoder
(no ROS installation needed). Rerun's own MCAP importer draws neither JointTrajectory nor
MarkerArray, so this module draws them itself. The recording is named after the bag
(its folder, or the ``.mcap`` file's stem).

What viz reads (the node's contract)
------------------------------------
Topics are matched by their trailing name, so a namespace prefix (``/robot1/``) is
allowed; record one robot a bag (two namespaces land on the same entities).

========================  ===================================  ===========================================
topic                     type                                 content
========================  ===================================  ===========================================
``joint_states``          sensor_msgs/msg/JointState           the input: ``header.stamp`` is the sample's
                                                               time (0: the node used its receive time,
                                                               which is then the log time)
``cable/markers``         visualization_msgs/msg/MarkerArray   one per output tick, every marker ``ADD``,
                                                               ``frame_id`` ``world``, ``header.stamp`` =
                                                               the stamp of the joint sample the state
                                                               comes from (below)
``cable/strain``,         std_msgs/msg/Float64MultiArray       one value per point of interest, names in
``cable/stress``,                                              ``layout.dim[0].label`` (comma separated);
``cable/damage_rate``,                                         written with the same log time as the tick's
``cable/damage``                                               ``cable/markers`` (that pairs them)
``joint_trajectory``      trajectory_msgs/msg/JointTrajectory  a planned motion (stamp 0: starts on receipt)
``diagnostics``           diagnostic_msgs/msg/DiagnosticArray  statuses; ``cable_sim: fatigue`` gives
                                                               ``critical_point`` and ``predicted_life_h``
``cable/scene``           std_msgs/msg/String (optional,       the scene the node ran: its TOML text,
                          transient local)                     shown in ``/summary``
========================  ===================================  ===========================================

Markers of ``cable/markers``, by namespace:

- ``cable``: ``LINE_STRIP``, the centre line (points in the marker's pose), per-point
  ``colors``; ``scale.x`` the tube's diameter, m: the section's equivalent diameter
  ``2 sqrt(width height / pi)`` (the node sends the width today; the same for a round
  cable, 11 % thinner for a square one). Drawn as a tube of capsules (:mod:`viz.geometry`).
- ``poi``: ``SPHERE_LIST`` (or ``POINTS``), the points of interest in the order of the
  arrays' labels (or named by ``text``, comma separated).
- ``robot``: one marker per link shape, stable ``id`` per shape, ``text`` the link name
  (optional), ``pose`` the shape's world pose (link pose times the visual origin),
  ``color`` RGBA: ``MESH_RESOURCE`` (``mesh_resource`` ``file:///abs/path.stl`` or an
  absolute path; STL, OBJ, GLB, glTF; ``scale`` the mesh scale), ``CUBE`` (``scale`` the
  edge lengths), ``CYLINDER`` (``scale.x`` the diameter, ``scale.z`` the length, along the
  pose's z), ``SPHERE`` (``scale.x`` the diameter), ``LINE_LIST`` / ``LINE_STRIP`` (the
  link skeleton in the pose's frame; ``scale.x`` the capsule diameter). ``package://``
  names are not resolved here: the node resolves them (``cable_sim.mechanics.visuals``). The robot
  is drawn see-through (the colour's alpha is capped). A mesh that cannot be drawn is
  left out, and the recording says so once. A bag without robot markers (today's node)
  is drawn without the robot, with a one-line note; the world axes are always drawn.

viz has no transform tree: a marker in a frame other than ``world`` is drawn as if it were
in ``world``, with a note.

Time
----
``sim_time`` is the input clock: the header stamp of the joint sample each message comes
from, in seconds from the first joint sample (or, without joint states, from the first
output tick). Every message is also on ``log_time`` (the recorder's log time).

- Joint states: their stamps. Output ticks: the ``cable/markers`` stamp; the arrays of the
  tick (same log time, same namespace) take it, so the plots and the 3-D view show the
  same instant. An array with no marker of its tick is placed at the newest joint sample
  logged by then (the node's lag then remains; the summary says so).
- Stale repeats: an output whose stamp does not advance past the previous kept one (the
  node republishes its last state after the input stops) is dropped.
- ``/diagnostics`` stamps are the node's wall clock: each status is placed at the output
  tick logged last before it (the state it reports on); before the first tick, at 0.
- A trajectory with stamp 0 starts at the newest joint sample logged by then; its points
  at that time plus ``time_from_start``.

The cable is coloured by a field on a fixed scale over the bag: the points' values of
``cable/damage`` (default), ``damage_rate``, ``stress`` or ``strain``, each segment holding
the value of the nearest point's station (top and bottom of a station combined: the larger
damage, the larger-magnitude strain or stress); ``--color-by markers`` keeps the node's
own colours (their scale changes over time: the largest strain so far).
"""

from __future__ import annotations

import re
import struct
import warnings
from bisect import bisect_right
from collections import defaultdict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap_ros2.decoder import DecoderFactory

from viz.blueprint import PlotSpec
from viz.colormap import ColorScale
from viz.from_run import (CRITICAL_COLOR, CRITICAL_LABEL_COLOR, POI_COLOR, POI_RADIUS, RING_RADIUS, _log_static_scene,
                          scene_bounds)
from viz.geometry import ring_points, tube_capsules, unit
from viz.legend import log_legend
from viz.plots import Series, log_group
from viz.robot import RobotNotes, log_shape, skeleton_radius
from viz.timeline import LOG_TIMELINE, TIMELINE, entity_path, send_rows

__all__ = ["BagContent", "bag_files", "bag_name", "log_bag", "match_topic", "read_bag"]

# trailing topic name -> (stream, message type)
_TOPICS = {
    "cable/markers": ("markers", "visualization_msgs/msg/MarkerArray"),
    "cable/strain": ("strain", "std_msgs/msg/Float64MultiArray"),
    "cable/stress": ("stress", "std_msgs/msg/Float64MultiArray"),
    "cable/damage_rate": ("damage_rate", "std_msgs/msg/Float64MultiArray"),
    "cable/damage": ("damage", "std_msgs/msg/Float64MultiArray"),
    "cable/scene": ("scene", "std_msgs/msg/String"),
    "joint_states": ("joint_states", "sensor_msgs/msg/JointState"),
    "joint_trajectory": ("joint_trajectory", "trajectory_msgs/msg/JointTrajectory"),
    "diagnostics": ("diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
}
_ARRAY_STREAMS = ("strain", "stress", "damage_rate", "damage")
#: Each array stream's words and unit.
_ARRAY_WORDS = {
    "strain": ("Axial strain at the points", "1"),
    "stress": ("Axial stress at the points", "Pa"),
    "damage_rate": ("Damage rate (Miner, {method})", "1/s"),
    "damage": ("Accumulated damage (Miner sum, {method})", "1"),
}
FIELDS = ("damage", "damage_rate", "stress", "strain", "markers")

# visualization_msgs/msg/Marker constants
_CUBE, _SPHERE, _CYLINDER, _LINE_STRIP, _LINE_LIST, _SPHERE_LIST, _POINTS, _MESH, _ADD = 1, 2, 3, 4, 5, 7, 8, 10, 0
# diagnostic_msgs/msg/DiagnosticStatus level -> TextLog level
_DIAGNOSTIC_LEVELS = {0: "INFO", 1: "WARN", 2: "ERROR", 3: "WARN"}
_DIAGNOSTIC_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
_FATIGUE_STATUS = "cable_sim: fatigue"

_NS = 1_000_000_000


def match_topic(topic: str) -> tuple[str, str] | None:
    """``(stream, type)`` of a topic by its trailing name, or None if not ours."""
    name = "/" + topic.strip("/")
    for suffix, entry in _TOPICS.items():
        if name.endswith("/" + suffix):
            return entry
    return None


def _prefix(topic: str) -> str:
    """The namespace of a topic: what comes before its trailing name."""
    name = "/" + topic.strip("/")
    for suffix in _TOPICS:
        if name.endswith("/" + suffix):
            return name[: -len(suffix) - 1]
    return name


def _natural_key(path: Path) -> list:
    # rosbag2 splits are <name>_0.mcap, <name>_1.mcap, ...; _10 comes after _9
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", path.name)]


def bag_files(path: str | Path) -> list[Path]:
    """The MCAP files of a bag: the file itself, or a bag directory's ``*.mcap`` in split order.

    Raises
    ------
    FileNotFoundError
        If ``path`` is neither an ``.mcap`` file nor a directory holding one.
    """
    path = Path(path)
    if path.is_file() and path.suffix == ".mcap":
        return [path]
    files = sorted(path.glob("*.mcap"), key=_natural_key) if path.is_dir() else []
    if not files:
        raise FileNotFoundError(f"{path} is not a bag (no .mcap file)")
    return files


def bag_name(path: str | Path) -> str:
    """A bag's name: its folder's, or a bare file's stem without the split suffix (``run1_0`` -> ``run1``)."""
    path = Path(path).resolve()
    if path.is_dir():
        return path.name
    stem = re.sub(r"_\d+$", "", path.stem)
    return stem or path.stem


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class _When:
    """When a message happened: its topic, header stamp (0 if none) and log time, in ns."""

    topic: str
    stamp_ns: int
    log_ns: int


@dataclass
class _Shape:
    """A ``robot`` marker: one link shape, in its pose."""

    key: str
    type: int
    pose: np.ndarray  # (4, 4) world
    scale: np.ndarray  # (3,)
    color: np.ndarray  # (4,) in [0, 1]
    mesh: str = ""
    points: np.ndarray | None = None  # (m, 3) in the pose's frame, line markers


@dataclass
class _Markers:
    when: _When
    cable: tuple | None = None  # (points (m, 3), point colours (m, 4) uint8, diameter)
    poi: tuple | None = None  # (points (p, 3), labels or None)
    robot: list[_Shape] = field(default_factory=list)


@dataclass
class BagContent:
    """What was read from a bag, before it is put on the timeline.

    Attributes
    ----------
    path : pathlib.Path
        The bag.
    topics : dict of str to str
        Topics read, by name, with their stream.
    skipped : dict of str to str
        Topics not read, with the reason.
    markers : list
        One entry per MarkerArray message.
    arrays : dict
        ``stream -> list of (when, names, values)`` for the Float64MultiArray streams.
    joint_states : list
        ``(when, names, positions)`` per message.
    trajectory : list
        ``(when, joint names, [(time_from_start_ns, positions), ...])`` per message.
    diagnostics : list
        ``(when, level, text, status name, values dict)`` per status.
    scene : str or None
        The last ``cable/scene`` text.
    frames_seen : set of str
        Marker frame ids other than ``world`` (drawn as if they were ``world``).
    counts : dict of str to int
        Messages read per topic.
    """

    path: Path
    topics: dict[str, str] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    markers: list[_Markers] = field(default_factory=list)
    arrays: dict[str, list] = field(default_factory=lambda: defaultdict(list))
    joint_states: list = field(default_factory=list)
    trajectory: list = field(default_factory=list)
    diagnostics: list[tuple] = field(default_factory=list)
    scene: str | None = None
    counts: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    frames_seen: set[str] = field(default_factory=set)

    @property
    def name(self) -> str:
        """The recording's name: the bag's (:func:`bag_name`)."""
        return bag_name(self.path)

    def whens(self) -> Iterator[_When]:
        """Every message time read."""
        yield from (m.when for m in self.markers)
        for samples in self.arrays.values():
            yield from (w for w, _, _ in samples)
        yield from (w for w, _, _ in self.joint_states)
        yield from (w for w, _, _ in self.trajectory)
        yield from (d[0] for d in self.diagnostics)


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def _when(topic: str, header: Any, log_time_ns: int) -> _When:
    stamp = _stamp_ns(header.stamp) if header is not None else 0
    return _When(topic, stamp, int(log_time_ns))


def read_bag(path: str | Path) -> BagContent:
    """Read the node's topics from a bag.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.

    Returns
    -------
    BagContent

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a bag.
    ValueError
        If the bag holds none of the node's topics (the message lists the ones
        it holds).

    Warns
    -----
    UserWarning
        For a file that ends early (a recorder that died): its messages up to
        the damage are used. For messages that do not decode.
    """
    content = BagContent(Path(path))
    present: dict[str, str] = {}
    for file in bag_files(path):
        _read_file(file, content, present)
    if not content.topics:
        listing = ", ".join(f"{t} ({ty})" for t, ty in sorted(present.items())) or "none"
        raise ValueError(f"bag {path} holds none of the cable-sim node's topics; topics present: {listing}")
    return content


def _read_file(file: Path, content: BagContent, present: dict[str, str]) -> None:
    # Schema ids are per file, so each file gets its own decoder cache.
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    with open(file, "rb") as stream:
        # A non-seeking reader reads records in file order and needs no summary
        # section, so a file whose recorder died (no footer) still reads.
        records = NonSeekingReader(stream).iter_messages(log_time_order=False)
        while True:
            try:
                schema, channel, message = next(records)
            except StopIteration:
                return
            except (McapError, EOFError, struct.error, ValueError) as exc:
                warnings.warn(
                    f"{file} ends early (recorder stopped?); read up to the damage "
                    f"({type(exc).__name__}: {exc})",
                    stacklevel=3,
                )
                return
            topic = channel.topic
            type_name = schema.name if schema is not None else ""
            present[topic] = type_name
            decoder = decoders.get(channel.id)
            if decoder is None:
                if topic in content.skipped:
                    continue
                decoder = _decoder_for(factory, topic, channel, schema, content)
                if decoder is None:
                    continue
                decoders[channel.id] = decoder
            stream_name = content.topics[topic]
            try:
                msg = decoder(message.data)
            except Exception as exc:  # noqa: BLE001  (a corrupt message must not end the conversion)
                warnings.warn(f"{file}: a message on {topic} does not decode ({exc}); skipped", stacklevel=3)
                continue
            content.counts[topic] += 1
            _collect(content, stream_name, topic, msg, message.log_time)


def _decoder_for(factory: DecoderFactory, topic: str, channel: Any, schema: Any, content: BagContent):
    match = match_topic(topic)
    if match is None:
        content.skipped[topic] = "not a cable-sim topic"
        return None
    stream_name, expected = match
    type_name = schema.name if schema is not None else ""
    if type_name != expected:
        content.skipped[topic] = f"type {type_name or '(none)'}, expected {expected}"
        return None
    try:
        decoder = factory.decoder_for(channel.message_encoding, schema)
    except McapError as exc:
        decoder, reason = None, str(exc)
    else:
        reason = f"no decoder for encoding {channel.message_encoding!r}, schema {schema.encoding!r}"
    if decoder is None:
        content.skipped[topic] = reason
        return None
    content.topics[topic] = stream_name
    return decoder


def _collect(content: BagContent, stream: str, topic: str, msg: Any, log_time: int) -> None:
    if stream == "markers":
        _collect_markers(content, topic, msg, log_time)
    elif stream in _ARRAY_STREAMS:
        names, values = _array_values(msg)
        content.arrays[stream].append((_when(topic, None, log_time), names, values))
    elif stream == "joint_states":
        when = _when(topic, msg.header, log_time)
        content.joint_states.append((when, list(msg.name), [float(p) for p in msg.position]))
    elif stream == "joint_trajectory":
        when = _when(topic, msg.header, log_time)
        points = [(_stamp_ns(p.time_from_start), [float(x) for x in p.positions]) for p in msg.points]
        content.trajectory.append((when, list(msg.joint_names), points))
    elif stream == "scene":
        content.scene = str(msg.data)
    elif stream == "diagnostics":
        when = _when(topic, msg.header, log_time)
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(bytes(status.level), "little")
            text = f"[{status.name}] {_DIAGNOSTIC_NAMES.get(level, level)}: {status.message}"
            if status.hardware_id:
                text += f" ({status.hardware_id})"
            values = {kv.key: kv.value for kv in status.values}
            content.diagnostics.append((when, _DIAGNOSTIC_LEVELS.get(level, "WARN"), text, status.name, values))


def _array_values(msg: Any) -> tuple[list[str], list[float]]:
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


def _collect_markers(content: BagContent, topic: str, msg: Any, log_time: int) -> None:
    markers = [m for m in msg.markers if m.action == _ADD]
    if not markers:
        return
    entry = _Markers(_when(topic, markers[0].header, log_time))
    for marker in markers:
        if marker.header.frame_id not in ("", "world"):
            content.frames_seen.add(marker.header.frame_id)
        if marker.ns == "cable" and marker.type == _LINE_STRIP and len(marker.points) >= 2:
            points, colors = _marker_points(marker)
            entry.cable = (points, colors, float(marker.scale.x))
        elif marker.ns == "poi" and marker.type in (_SPHERE_LIST, _POINTS):
            points, _ = _marker_points(marker)
            labels = [s.strip() for s in marker.text.split(",")] if marker.text else []
            entry.poi = (points, labels if len(labels) == len(points) else None)
        elif marker.ns == "robot":
            key = marker.text.strip() or f"id{marker.id}"
            if marker.text.strip():
                key = f"{key}/id{marker.id}"
            points = None
            if marker.type in (_LINE_LIST, _LINE_STRIP):
                points = np.array([(p.x, p.y, p.z) for p in marker.points], dtype=float).reshape(-1, 3)
            entry.robot.append(_Shape(key, int(marker.type), _pose(marker.pose),
                                      np.array([marker.scale.x, marker.scale.y, marker.scale.z], dtype=float),
                                      np.clip([marker.color.r, marker.color.g, marker.color.b, marker.color.a], 0, 1),
                                      _mesh_path(marker.mesh_resource), points))
    if entry.cable or entry.poi or entry.robot:
        content.markers.append(entry)


# --------------------------------------------------------------------------
# The clock
# --------------------------------------------------------------------------


class _Clock:
    """Every message's place on ``sim_time`` (see the module docstring), in ns of the input clock."""

    def __init__(self, content: BagContent) -> None:
        # joint samples: (log time, input stamp), by log time
        inputs = sorted((w.log_ns, w.stamp_ns or w.log_ns) for w, _, _ in content.joint_states)
        self.input_log = [a for a, _ in inputs]
        self.input_stamp = [b for _, b in inputs]
        # output ticks: markers, kept while their stamps advance
        self.kept: list[_Markers] = []
        self.dropped = 0
        last = None
        for m in sorted(content.markers, key=lambda m: m.when.log_ns):
            stamp = m.when.stamp_ns or self.input_at(m.when.log_ns)
            if last is not None and stamp <= last:
                self.dropped += 1
                continue
            last = stamp
            self.kept.append(m)
        self.tick_stamp = {(_prefix(m.when.topic), m.when.log_ns): m.when.stamp_ns or self.input_at(m.when.log_ns)
                           for m in self.kept}
        self.tick_log = [m.when.log_ns for m in self.kept]
        self.tick_stamps = [self.tick_stamp[(_prefix(m.when.topic), m.when.log_ns)] for m in self.kept]
        marker_logs = {(_prefix(m.when.topic), m.when.log_ns) for m in content.markers}
        self.marker_logs = marker_logs
        if self.input_stamp:
            self.origin = min(self.input_stamp)
        elif self.tick_stamps:
            self.origin = min(self.tick_stamps)
        else:
            whens = list(content.whens())
            self.origin = min((w.log_ns for w in whens), default=0)

    def input_at(self, log_ns: int) -> int:
        """The stamp of the newest joint sample logged at or before ``log_ns`` (the first one before any)."""
        if not self.input_stamp:
            return log_ns
        i = bisect_right(self.input_log, log_ns) - 1
        return self.input_stamp[max(i, 0)]

    def tick_at(self, log_ns: int) -> int:
        """The stamp of the kept output tick logged last at or before ``log_ns`` (the origin before any)."""
        i = bisect_right(self.tick_log, log_ns) - 1
        return self.tick_stamps[i] if i >= 0 else self.origin

    def output(self, when: _When) -> int | None:
        """The stamp of an output array: its tick's; None if that tick was dropped as stale."""
        key = (_prefix(when.topic), when.log_ns)
        if key in self.tick_stamp:
            return self.tick_stamp[key]
        if key in self.marker_logs:
            return None  # its tick was a stale repeat
        return self.input_at(when.log_ns)

    def seconds(self, stamp_ns: int) -> float:
        return (stamp_ns - self.origin) / _NS


# --------------------------------------------------------------------------
# Logging
# --------------------------------------------------------------------------


def _set_time(rec: rr.RecordingStream, seconds: float, log_ns: int) -> None:
    rec.set_time(TIMELINE, duration=seconds)
    rec.set_time(LOG_TIMELINE, timestamp=np.datetime64(int(log_ns), "ns"))


def log_bag(
    rec: rr.RecordingStream,
    content: BagContent,
    color_by: str | None = None,
    labels: Sequence[str] = (),
) -> dict[str, Any]:
    """Log what :func:`read_bag` collected.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording to log to.
    content : BagContent
        The bag's messages.
    color_by : str, optional
        The field that colours the cable (:data:`FIELDS`); default ``damage`` when the bag
        has ``cable/damage``, else ``strain``.
    labels : sequence of str, optional
        Points of interest to name besides the critical point.

    Returns
    -------
    dict
        ``main``, ``more`` (lists of PlotSpec), ``plot_groups``, ``frames`` (output ticks
        kept), ``time_range`` (two floats or None), ``scale`` (ColorScale or None),
        ``bounds``, ``notes`` (list of str) and ``dropped`` (stale ticks).

    Raises
    ------
    ValueError
        If ``color_by`` is not one of :data:`FIELDS`.
    """
    if color_by is not None and color_by not in FIELDS:
        raise ValueError(f"the cable's colour must be one of {', '.join(FIELDS)}, got {color_by!r}")
    clock = _Clock(content)
    notes: list[str] = []
    geometry = [m.cable[0] for m in clock.kept if m.cable] + [
        s.pose[:3, 3][None] for m in clock.kept for s in m.robot]
    bounds = scene_bounds(*geometry)
    extent = float(max(np.linalg.norm(bounds[1] - bounds[0]), 1e-3)) if bounds is not None else 0.3
    _log_static_scene(rec, extent)
    arrays = _tick_arrays(content, clock)
    critical = _critical_point(content, arrays)
    text = _critical_text(content, critical) if critical else ""
    scale = _log_cable(rec, clock, arrays, color_by, critical, text, extent, labels, notes, _method(content))
    if not any(m.robot for m in clock.kept):
        notes.append("robot: the bag has no robot markers (namespace 'robot' on cable/markers); "
                     "drawn without the robot")
    else:
        _log_robot(rec, clock, extent, notes)
    main, more, groups, times = _log_plots(rec, content, clock, critical)
    if content.diagnostics:
        _log_diagnostics(rec, content.diagnostics, clock)
    if content.frames_seen:
        notes.append(f"markers: frame id(s) {', '.join(sorted(content.frames_seen))} drawn as 'world' "
                     "(viz has no transform tree; the node publishes in world)")
    if clock.dropped:
        notes.append(f"time: {clock.dropped} output tick(s) whose stamp did not advance (the node repeating "
                     "its last state) were dropped")
    unpaired = [s for s in _ARRAY_STREAMS if any(
        clock.output(w) is not None and (_prefix(w.topic), w.log_ns) not in clock.marker_logs
        for w, _, _ in content.arrays.get(s, []))]
    if unpaired:
        notes.append(f"time: {', '.join('cable/' + s for s in unpaired)} without markers of the same tick: "
                     "placed at the newest joint sample logged by then (the node's lag remains)")
    _log_summary(rec, content, clock, scale, critical, notes)
    seconds = [clock.seconds(clock.tick_stamps[i]) for i in range(len(clock.kept))] + times
    return {
        "main": main,
        "more": more,
        "plot_groups": groups,
        "frames": len(clock.kept),
        "time_range": [min(seconds), max(seconds)] if seconds else None,
        "scale": scale,
        "color_by": "markers" if scale is None and any(m.cable for m in clock.kept) else None,
        "bounds": scene_bounds(*[m.cable[0] for m in clock.kept if m.cable]),
        "notes": notes,
        "dropped": clock.dropped,
    }


def _tick_arrays(content: BagContent, clock: _Clock) -> dict[str, dict[int, dict[str, float]]]:
    """``stream -> tick stamp -> {point: value}`` for the arrays that pair with a kept tick."""
    out: dict[str, dict[int, dict[str, float]]] = {}
    for stream, samples in content.arrays.items():
        by_tick: dict[int, dict[str, float]] = {}
        for when, names, values in samples:
            if (_prefix(when.topic), when.log_ns) in clock.tick_stamp:
                by_tick[clock.tick_stamp[(_prefix(when.topic), when.log_ns)]] = dict(zip(names, values, strict=True))
        out[stream] = by_tick
    return out


def _critical_text(content: BagContent, critical: str) -> str:
    """The critical point's label, with the node's last predicted life when it gave one."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("critical_point") == critical:
            try:
                hours = float(values.get("predicted_life_h", "nan"))
            except ValueError:
                break
            if np.isfinite(hours):
                return f"{critical}: critical point, predicted life {hours:.3g} h ({values.get('method', '')})"
            break
    return f"{critical}: critical point"


def _method(content: BagContent) -> str:
    """The damage's mean-stress method: the last ``cable_sim: fatigue`` status's ``method``."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("method"):
            return values["method"]
    return "first method"


def _critical_point(content: BagContent, arrays: dict) -> str | None:
    """The last ``cable_sim: fatigue`` status's ``critical_point``, else the largest damage at the end."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("critical_point"):
            return values["critical_point"]
    damage = arrays.get("damage", {})
    if damage:
        last = damage[max(damage)]
        return max(last, key=last.get) if last else None
    return None


def _station_values(names: list[str], values: dict[str, float], stations: np.ndarray, field_name: str) -> np.ndarray:
    """Per station vertex: the combined value of the points there (NaN where none is known)."""
    out = {}
    for name, s in zip(names, stations, strict=True):
        v = values.get(name)
        if v is None or not np.isfinite(v):
            continue
        if s not in out:
            out[s] = v
        elif field_name in ("damage", "damage_rate"):
            out[s] = max(out[s], v)
        elif abs(v) > abs(out[s]):
            out[s] = v
    return out


def _log_cable(rec: rr.RecordingStream, clock: _Clock, arrays: dict, color_by: str | None, critical: str | None,
               critical_text: str, extent: float, labels: Sequence[str], notes: list[str],
               method: str) -> ColorScale | None:
    """The cable tube, its colours and scale, the points, the critical point and labels, tick by tick."""
    ticks = [m for m in clock.kept if m.cable is not None]
    if not ticks:
        return None
    field_name = color_by or ("damage" if arrays.get("damage") else "strain")
    names_from_arrays = next((list(v) for s in _ARRAY_STREAMS for v in arrays.get(s, {}).values()), [])
    # stations: per tick, the points' nearest centre-line vertex
    per_tick = []
    for m in ticks:
        points = m.cable[0]
        names, stations, poi = [], np.zeros(0, int), None
        if m.poi is not None:
            poi = m.poi[0]
            names = m.poi[1] or (names_from_arrays if len(names_from_arrays) == len(poi) else [])
            stations = np.argmin(np.linalg.norm(points[None] - poi[:, None], axis=-1), axis=1)
        per_tick.append((names, stations, poi))
    segment_values = None
    if field_name != "markers":
        if not arrays.get(field_name):
            notes.append(f"cable: the bag has no cable/{field_name}; coloured by the markers' own colours")
            field_name = "markers"
        else:
            segment_values = []
            for m, (names, stations, _) in zip(ticks, per_tick, strict=True):
                k = len(m.cable[0])
                values = arrays[field_name].get(clock.tick_stamp[(_prefix(m.when.topic), m.when.log_ns)], {})
                seg = np.full(k - 1, np.nan)
                by_station = _station_values(names, values, stations, field_name) if len(names) else {}
                if by_station:
                    s = np.array(sorted(by_station))
                    mids = np.arange(k - 1) + 0.5
                    nearest = s[np.argmin(np.abs(mids[:, None] - s[None]), axis=1)]
                    seg = np.array([by_station[i] for i in nearest])
                segment_values.append(seg)
            if all(np.all(np.isnan(v)) for v in segment_values):
                notes.append("cable: the points of interest could not be matched to the poi markers; "
                             "coloured by the markers' own colours")
                field_name, segment_values = "markers", None
    scale = None
    if segment_values is not None:
        words, unit_name = _ARRAY_WORDS[field_name]
        words = words.format(method=method)
        scale = ColorScale.for_values(field_name, words[0].lower() + words[1:], unit_name,
                                      np.concatenate(segment_values))
    radius_fallback = 0.01 * extent
    crit_t, crit_v = [], []
    for i, m in enumerate(ticks):
        points, colors, diameter = m.cable
        radius = diameter / 2 if diameter > 0 else radius_fallback
        _set_time(rec, clock.seconds(clock.tick_stamp[(_prefix(m.when.topic), m.when.log_ns)]), m.when.log_ns)
        start, quats, lengths = tube_capsules(points[None])
        if segment_values is not None:
            seg_colors = scale.colors(segment_values[i])
        else:  # a segment shows the mean of its two end colours, as RViz does at its middle
            seg_colors = np.rint((colors[:-1, :3].astype(float) + colors[1:, :3]) / 2).astype(np.uint8)
        rec.log("/world/cable", rr.Capsules3D(translations=start[0], quaternions=quats[0], lengths=lengths[0],
                                              radii=[radius], colors=seg_colors, fill_mode="solid"), strict=True)
        names, stations, poi = per_tick[i]
        if poi is None:
            continue
        tangent = _tangents(points, stations)
        axis = points[stations]
        radial = poi - axis
        radial -= np.sum(radial * tangent, axis=-1, keepdims=True) * tangent
        up = np.array([0.0, 0.0, 1.0])
        fallback = unit(up - np.sum(up * tangent, axis=-1, keepdims=True) * tangent, fallback=(0.0, 1.0, 0.0))
        out = np.where(np.linalg.norm(radial, axis=-1, keepdims=True) < 1e-9, fallback, unit(radial))
        surface = axis + radius * out
        rec.log("/world/poi", rr.Points3D(surface, colors=[POI_COLOR], radii=POI_RADIUS,
                                          labels=names or None, show_labels=False), strict=True)
        if critical in names:
            j = names.index(critical)
            ring = ring_points(axis[j][None], tangent[j][None], 1.6 * radius)[0]
            rec.log("/world/critical/ring", rr.LineStrips3D([ring], colors=[CRITICAL_COLOR], radii=RING_RADIUS),
                    strict=True)
            length = max(5 * radius, 0.06 * extent)
            tip = surface[j] + 0.6 * radius * out[j]
            tail = tip + length * out[j]
            rec.log("/world/critical/pointer", rr.Arrows3D(origins=[tail], vectors=[tip - tail],
                                                           colors=[CRITICAL_LABEL_COLOR], radii=rr.Radius.ui_points(2.0)),
                    strict=True)
            rec.log("/world/critical/label", rr.Points3D([tail], labels=[critical_text],
                                                         colors=[CRITICAL_LABEL_COLOR], radii=rr.Radius.ui_points(4.0),
                                                         show_labels=True), strict=True)
            if segment_values is not None:
                seg = int(min(stations[j], len(points) - 2))
                crit_t.append(clock.seconds(clock.tick_stamp[(_prefix(m.when.topic), m.when.log_ns)]))
                crit_v.append(segment_values[i][seg])
        chosen = [n for n in dict.fromkeys(labels) if n in names and n != critical]
        if chosen:
            idx = [names.index(n) for n in chosen]
            rec.log("/world/labels", rr.Points3D(surface[idx] + 3 * radius * out[idx], labels=chosen,
                                                 colors=[(255, 255, 255)], radii=POI_RADIUS, show_labels=True),
                    strict=True)
    rec.reset_time()
    missing = [n for n in labels if not any(n in names for names, _, _ in per_tick)]
    if missing:
        notes.append(f"labels: no point named {', '.join(missing)} in the bag")
    if scale is not None:
        log_legend(rec, scale, np.array(crit_t) if crit_t else None, np.array(crit_v) if crit_v else None)
    return scale


def _tangents(points: np.ndarray, stations: np.ndarray) -> np.ndarray:
    seg = np.minimum(stations, len(points) - 2)
    return unit(points[seg + 1] - points[seg], fallback=(1.0, 0.0, 0.0))


def _log_robot(rec: rr.RecordingStream, clock: _Clock, extent: float, notes: list[str]) -> None:
    """Each robot marker: its pose on the timeline, its shape whenever it changes."""
    last: dict[str, tuple] = {}
    robot_notes = RobotNotes()
    reported: set[str] = set()
    lengths = [np.linalg.norm(np.diff(s.points, axis=0), axis=-1).max(initial=0.0)
               for m in clock.kept for s in m.robot if s.points is not None and len(s.points) > 1]
    radius = skeleton_radius(np.array(lengths), 0.005 * extent)
    kinds = {_MESH: "mesh", _CUBE: "box", _CYLINDER: "cylinder", _SPHERE: "sphere"}
    for m in clock.kept:
        if not m.robot:
            continue
        _set_time(rec, clock.seconds(clock.tick_stamp[(_prefix(m.when.topic), m.when.log_ns)]), m.when.log_ns)
        for shape in m.robot:
            entity = entity_path("world", "robot", *shape.key.split("/"))
            rec.log(entity, rr.Transform3D(translation=shape.pose[:3, 3], mat3x3=shape.pose[:3, :3]), strict=True)
            signature = (shape.type, tuple(shape.scale), tuple(shape.color), shape.mesh,
                         None if shape.points is None else shape.points.tobytes())
            if last.get(shape.key) == signature:
                continue
            last[shape.key] = signature
            geometry = entity_path("world", "robot", *shape.key.split("/"), "shape")
            if shape.type in kinds:
                size = {
                    _MESH: shape.scale,
                    _CUBE: shape.scale,
                    _CYLINDER: np.array([shape.scale[0] / 2, shape.scale[2], 0.0]),
                    _SPHERE: np.array([shape.scale[0] / 2, 0.0, 0.0]),
                }[shape.type]
                notes_for = robot_notes if shape.key not in reported else None
                reported.add(shape.key)
                log_shape(rec, geometry, kinds[shape.type], size, mesh=shape.mesh, color=shape.color,
                          notes=notes_for, static=False)
            elif shape.points is not None and len(shape.points) >= 2:
                p = shape.points
                segments = p[: len(p) // 2 * 2].reshape(-1, 2, 3) if shape.type == _LINE_LIST else np.stack(
                    [p[:-1], p[1:]], axis=1)
                start, quats, seg_len = tube_capsules(segments)  # each segment a 2-point polyline
                r = shape.scale[0] / 2 if shape.scale[0] > 0 else radius
                rgba = np.rint(np.clip(shape.color, 0, 1) * 255).astype(np.uint8)
                rgba[3] = min(rgba[3], 110)
                rec.log(geometry, rr.Capsules3D(translations=start[:, 0], quaternions=quats[:, 0],
                                                lengths=seg_len[:, 0], radii=[r], colors=[rgba], fill_mode="solid"),
                        strict=True)
    rec.reset_time()
    notes.extend(robot_notes.lines())


def _series_of(samples: list[tuple[int, int, dict[str, float]]], label: str, unit: str,
               group: str, clock: _Clock) -> Series:
    """A plot group from ``(stamp, log_ns, {name: value})`` samples (a name may be missing in some)."""
    names = list(dict.fromkeys(n for _, _, v in samples for n in v))
    times, logs, values = {}, {}, {}
    for name in names:
        rows = [(clock.seconds(s), log, v[name]) for s, log, v in samples if name in v]
        times[name] = np.array([r[0] for r in rows])
        logs[name] = np.array([r[1] for r in rows], dtype=np.int64)
        values[name] = np.array([r[2] for r in rows])
    t = np.concatenate(list(times.values())) if times else np.zeros(0)
    return Series(group, label, unit, t, values, times=times, log_ns=logs)


def _log_plots(rec: rr.RecordingStream, content: BagContent, clock: _Clock,
               critical: str | None) -> tuple[list[PlotSpec], list[PlotSpec], list[str], list[float]]:
    series: dict[str, Series] = {}
    times: list[float] = []
    for stream in _ARRAY_STREAMS:
        samples = []
        last = None
        for when, names, values in sorted(content.arrays.get(stream, []), key=lambda s: s[0].log_ns):
            stamp = clock.output(when)
            if stamp is None or (last is not None and stamp <= last):
                continue  # a stale repeat
            last = stamp
            samples.append((stamp, when.log_ns, dict(zip(names, values, strict=True))))
        if samples:
            words, unit_name = _ARRAY_WORDS[stream]
            series[stream] = _series_of(samples, words.format(method=_method(content)), unit_name, stream, clock)
    if content.joint_states:
        samples = [(w.stamp_ns or w.log_ns, w.log_ns, dict(zip(n, p, strict=False)))
                   for w, n, p in sorted(content.joint_states, key=lambda s: s[0].log_ns)]
        series["joints"] = _series_of(samples, "Joint positions (measured)", "rad or m", "joints", clock)
    if content.trajectory:
        samples = []
        for w, names, points in content.trajectory:
            start = w.stamp_ns or clock.input_at(w.log_ns)
            for tfs, positions in points:
                samples.append((start + tfs, w.log_ns, dict(zip(names, positions, strict=False))))
        series["trajectory"] = _series_of(samples, "Commanded trajectory", "rad or m", "trajectory", clock)
    for s in series.values():
        times += [float(v.min()) for v in s.times.values() if v.size] + [float(v.max()) for v in s.times.values()
                                                                         if v.size]
    shown = {critical} if critical else None
    main, more = [], []
    for group in ("strain", "damage"):
        if group in series:
            has = critical in series[group].values
            main.append(log_group(rec, series.pop(group), shown if has else None, critical))
    for group in ("stress", "damage_rate", "joints", "trajectory"):
        if group in series:
            per_point = group in _ARRAY_STREAMS and critical in series[group].values
            more.append(log_group(rec, series.pop(group), shown if per_point else None, critical))
    return main, more, [spec.origin.split("/")[-1] for spec in main + more], times


def _log_summary(rec: rr.RecordingStream, content: BagContent, clock: _Clock, scale: ColorScale | None,
                 critical: str | None, notes: list[str]) -> None:
    """What was read, the clock, the colour scale and the notes, as a Markdown document."""
    lines = [f"# Bag `{content.name}`", "", f"Path: `{content.path}`", ""]
    if critical:
        lines += [f"Critical point (node's last fatigue status): **{critical}**", ""]
    lines += ["| topic | stream | messages |", "| --- | --- | --- |"]
    for topic, stream in sorted(content.topics.items()):
        lines.append(f"| `{topic}` | {stream} | {content.counts.get(topic, 0)} |")
    if content.skipped:
        lines += ["", "Not shown:", ""]
        lines += [f"- `{topic}`: {reason}" for topic, reason in sorted(content.skipped.items())]
    lines += ["", "`sim_time`: header stamps of the joint samples the outputs come from, seconds from the first "
              "joint sample; `log_time`: when the recorder logged each message. `/diagnostics` statuses sit at "
              "the output tick logged last before them."]
    if scale is not None:
        lines += ["", "## Cable colour", "", f"{scale.label} ({scale.unit}), each segment holding its nearest "
                  f"point's station: {scale.description}."]
    if notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    if content.scene:
        lines += ["", "## Scene the node ran", "", "```toml", content.scene, "```"]
    rec.log("/summary", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True, strict=True)


def _log_diagnostics(rec: rr.RecordingStream, entries: list[tuple], clock: _Clock) -> None:
    """Each diagnostic status as a text-log entry, at the output tick it reports on."""
    texts = [e[2] for e in entries]
    levels = [e[1] for e in entries]
    t = np.array([clock.seconds(clock.tick_at(e[0].log_ns)) for e in entries])
    logs = np.array([e[0].log_ns for e in entries], dtype=np.int64)
    order = np.argsort(logs, kind="stable")
    texts, levels, t, logs = [texts[i] for i in order], [levels[i] for i in order], t[order], logs[order]
    send_rows(rec, "/log", t, 100, lambda a, b: rr.TextLog.columns(text=texts[a:b], level=levels[a:b]), log_ns=logs)
