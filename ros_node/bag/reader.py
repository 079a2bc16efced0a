"""Reading rosbag2 MCAP bags: topics, raw and deserialized messages in log-time order.

A file that was never closed (its writer was killed) is read up to its last complete
record, in file order, with a warning.
"""

from __future__ import annotations

import os
import struct
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import yaml  # noqa: E402
from mcap.exceptions import McapError  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap.records import Channel, Message, Schema  # noqa: E402
from mcap.stream_reader import StreamReader  # noqa: E402

from ros_node.bag.msgdefs import message_class  # noqa: E402
from ros_node.bag.qos import _parse_qos_profiles  # noqa: E402

__all__ = ["TopicInfo", "list_topics", "read_messages", "read_raw_messages"]

_MCAP_MAGIC = b"\x89MCAP0\r\n"

@dataclass(frozen=True)
class TopicInfo:
    """A topic recorded in a bag.

    Attributes
    ----------
    name : str
        Topic name as recorded.
    type_name : str
        Message type, ``pkg/msg/Type``.
    message_count : int
        Messages recorded on the topic.
    offered_qos_profiles : list of dict
        Offered QoS profiles in :func:`qos_to_dict` form (may be empty).
    """

    name: str
    type_name: str
    message_count: int
    offered_qos_profiles: list[dict] = field(default_factory=list)


def _mcap_files(bag_path: str | os.PathLike) -> list[Path]:
    """The MCAP files of a bag directory, or the file itself."""
    path = Path(bag_path)
    if not path.exists():
        raise FileNotFoundError(f"bag not found: {path}")
    if path.is_file():
        return [path]
    metadata = path / "metadata.yaml"
    if metadata.is_file():
        info = yaml.safe_load(metadata.read_text(encoding="utf-8")) or {}
        info = info.get("rosbag2_bagfile_information", {})
        if info.get("storage_identifier", "mcap") != "mcap":
            raise ValueError(f"bag {path} is stored as {info['storage_identifier']!r}, not mcap")
        if info.get("compression_mode"):
            raise ValueError(f"bag {path} uses rosbag2 file compression, which is not supported")
        files = [path / Path(p).name for p in info.get("relative_file_paths", [])]
        if files:
            return files
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise ValueError(f"no .mcap file in bag directory {path}")
    return files


def _is_finished(path: Path) -> bool:
    """Whether an MCAP file was closed (ends with the magic as well as starting with it).

    Raises
    ------
    ValueError
        If the file does not start with the MCAP magic.
    """
    with open(path, "rb") as stream:
        if stream.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            raise ValueError(f"{path} is not an MCAP file")
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(_MCAP_MAGIC):
            return False
        stream.seek(-len(_MCAP_MAGIC), os.SEEK_END)
        return stream.read() == _MCAP_MAGIC


def _scan_records(path: Path) -> Iterator[Any]:
    """Records of an unfinished MCAP file, in file order, up to its last whole record."""
    with open(path, "rb") as stream:
        records = StreamReader(stream).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except (McapError, EOFError, struct.error, ValueError) as exc:
                warnings.warn(
                    f"{path} was not closed (the writer stopped early); "
                    f"read its records up to the damage ({type(exc).__name__}: {exc})",
                    stacklevel=3,
                )
                return
            yield record


def _records(path: Path) -> Iterator[Any]:
    """All records of an MCAP file in file order; an unfinished file up to its damage."""
    if not _is_finished(path):
        yield from _scan_records(path)
        return
    with open(path, "rb") as stream:
        yield from StreamReader(stream).records


def _file_topics(path: Path) -> dict[str, TopicInfo]:
    """Topics of one MCAP file, from its summary or, failing that, by a scan."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    counts: dict[int, int] = {}
    summary = None
    if _is_finished(path):
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
    if summary is not None and summary.statistics is not None:
        schemas, channels = summary.schemas, summary.channels
        counts = dict(summary.statistics.channel_message_counts)
    else:
        for record in _records(path):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
    topics = {}
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        topics[channel.topic] = TopicInfo(
            name=channel.topic,
            type_name=schema.name if schema is not None else "",
            message_count=counts.get(channel.id, 0),
            offered_qos_profiles=_parse_qos_profiles(
                channel.metadata.get("offered_qos_profiles", "")
            ),
        )
    return topics


def list_topics(bag_path: str | os.PathLike) -> dict[str, TopicInfo]:
    """List the topics of a bag.

    Parameters
    ----------
    bag_path : str or os.PathLike
        Bag directory or ``.mcap`` file.

    Returns
    -------
    dict of str to TopicInfo
        Keyed by topic name, in recording order.

    Raises
    ------
    FileNotFoundError
        If the path does not exist.
    ValueError
        If it holds no MCAP bag.
    """
    topics: dict[str, TopicInfo] = {}
    for path in _mcap_files(bag_path):
        for name, info in _file_topics(path).items():
            if name in topics:
                info = TopicInfo(
                    name,
                    info.type_name,
                    topics[name].message_count + info.message_count,
                    topics[name].offered_qos_profiles,
                )
            topics[name] = info
    return topics


def read_raw_messages(
    bag_path: str | os.PathLike, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, str, int, bytes]]:
    """Iterate over the serialized messages of a bag in log-time order.

    A file that was never closed (its writer was killed) is read up to its
    last complete chunk, in file order, with a warning.

    Parameters
    ----------
    bag_path : str or os.PathLike
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics; all when None.

    Yields
    ------
    tuple
        ``(topic, type_name, log_time_ns, cdr_bytes)``.
    """
    wanted = None if topics is None else set(topics)
    for path in _mcap_files(bag_path):
        if _is_finished(path):
            with open(path, "rb") as stream:
                reader = make_reader(stream)
                for schema, channel, message in reader.iter_messages(
                    topics=None if wanted is None else sorted(wanted), log_time_order=True
                ):
                    type_name = schema.name if schema is not None else ""
                    yield channel.topic, type_name, message.log_time, message.data
            continue
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        for record in _scan_records(path):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels[record.channel_id]
                if wanted is None or channel.topic in wanted:
                    schema = schemas.get(channel.schema_id)
                    type_name = schema.name if schema is not None else ""
                    yield channel.topic, type_name, record.log_time, record.data


def read_messages(
    bag_path: str | os.PathLike, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, str, int, Any]]:
    """Iterate over the messages of a bag, deserialized, in log-time order.

    Parameters
    ----------
    bag_path : str or os.PathLike
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics; all when None.

    Yields
    ------
    tuple
        ``(topic, type_name, log_time_ns, ros_message)``; messages are
        deserialized with ``rclpy.serialization.deserialize_message``.
    """
    from rclpy.serialization import deserialize_message

    classes: dict[str, type] = {}
    for topic, type_name, log_time, data in read_raw_messages(bag_path, topics):
        cls = classes.get(type_name)
        if cls is None:
            cls = classes[type_name] = message_class(type_name)
        yield topic, type_name, log_time, deserialize_message(data, cls)
