"""A bag recorded by the cable-sim ROS node: what viz reads from it (the contract), and the reading.

A bag is a rosbag2 directory (``metadata.yaml`` and ``*.mcap``) or a bare ``.mcap`` file,
with ``ros2msg`` schemas and CDR messages, read with ``mcap`` and ``mcap_ros2``'s decoder
(no ROS installation needed). Rerun's own MCAP importer draws neither JointTrajectory nor
MarkerArray, so viz draws them itself. The recording is named after the bag
(its folder, or the ``.mcap`` file's stem).

This module reads the bag (:func:`read_bag`); :mod:`viz.bag_messages` decodes the markers
and arrays, :mod:`viz.bag_clock` places every message on the timelines (Time, below),
:mod:`viz.bag_cable` draws and colours the cable and :mod:`viz.bag_log` the rest
(:func:`viz.bag_log.log_bag`).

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
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap_ros2.decoder import DecoderFactory

from viz.bag_messages import Markers, When, array_values, decode_markers, stamp_ns, when_of

__all__ = ["ARRAY_STREAMS", "ARRAY_WORDS", "BagContent", "bag_files", "bag_name", "match_topic", "read_bag",
           "topic_prefix"]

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
#: The Float64MultiArray streams: one value per point of interest.
ARRAY_STREAMS = ("strain", "stress", "damage_rate", "damage")
#: Each array stream's words and unit.
ARRAY_WORDS = {
    "strain": ("Axial strain at the points", "1"),
    "stress": ("Axial stress at the points", "Pa"),
    "damage_rate": ("Damage rate (Miner, {method})", "1/s"),
    "damage": ("Accumulated damage (Miner sum, {method})", "1"),
}

# diagnostic_msgs/msg/DiagnosticStatus level -> TextLog level
_DIAGNOSTIC_LEVELS = {0: "INFO", 1: "WARN", 2: "ERROR", 3: "WARN"}
_DIAGNOSTIC_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def match_topic(topic: str) -> tuple[str, str] | None:
    """``(stream, type)`` of a topic by its trailing name, or None if not ours."""
    name = "/" + topic.strip("/")
    for suffix, entry in _TOPICS.items():
        if name.endswith("/" + suffix):
            return entry
    return None


def topic_prefix(topic: str) -> str:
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
    markers: list[Markers] = field(default_factory=list)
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

    def whens(self) -> Iterator[When]:
        """Every message time read."""
        yield from (m.when for m in self.markers)
        for samples in self.arrays.values():
            yield from (w for w, _, _ in samples)
        yield from (w for w, _, _ in self.joint_states)
        yield from (w for w, _, _ in self.trajectory)
        yield from (d[0] for d in self.diagnostics)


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
    elif stream in ARRAY_STREAMS:
        names, values = array_values(msg)
        content.arrays[stream].append((when_of(topic, None, log_time), names, values))
    elif stream == "joint_states":
        when = when_of(topic, msg.header, log_time)
        content.joint_states.append((when, list(msg.name), [float(p) for p in msg.position]))
    elif stream == "joint_trajectory":
        when = when_of(topic, msg.header, log_time)
        points = [(stamp_ns(p.time_from_start), [float(x) for x in p.positions]) for p in msg.points]
        content.trajectory.append((when, list(msg.joint_names), points))
    elif stream == "scene":
        content.scene = str(msg.data)
    elif stream == "diagnostics":
        when = when_of(topic, msg.header, log_time)
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(bytes(status.level), "little")
            text = f"[{status.name}] {_DIAGNOSTIC_NAMES.get(level, level)}: {status.message}"
            if status.hardware_id:
                text += f" ({status.hardware_id})"
            values = {kv.key: kv.value for kv in status.values}
            content.diagnostics.append((when, _DIAGNOSTIC_LEVELS.get(level, "WARN"), text, status.name, values))


def _collect_markers(content: BagContent, topic: str, msg: Any, log_time: int) -> None:
    entry = decode_markers(topic, msg, log_time, content.frames_seen)
    if entry is not None:
        content.markers.append(entry)
