"""Writing rosbag2-compatible MCAP bag directories (``BagWriter``).

Durability: the MCAP file is written through to the operating system record by record (no
user-space buffer), so when the writing process dies without :meth:`BagWriter.close`
everything up to the last finished chunk is on disk; the reader recovers it by scanning.
"""

from __future__ import annotations

import os
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

from mcap.writer import CompressionType, Writer  # noqa: E402

from ros_node.bag.cdr import serialize_cdr  # noqa: E402
from ros_node.bag.msgdefs import (  # noqa: E402
    _full_definition,
    _split_type_name,
    _type_hash,
    _type_name_of,
)
from ros_node.bag.qos import _qos_yaml_string, _yaml_map, qos_to_dict  # noqa: E402

__all__ = ["BagWriter", "DEFAULT_CHUNK_SIZE", "DEFAULT_MAX_CHUNK_AGE_S"]

#: Metadata version written by rosbag2 in ROS 2 Jazzy (rosbag2_storage 0.26).
ROSBAG2_METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
#: Chunk size before compression. Small enough that a crash loses little
#: (a chunk of 200-byte joint states at 100 Hz is about 6 s), large enough to
#: compress well.
DEFAULT_CHUNK_SIZE = 128 * 1024
#: A chunk older than this (wall-clock seconds) is finished at the next write,
#: which bounds the data a crash can lose at slow message rates.
DEFAULT_MAX_CHUNK_AGE_S = 2.0

class _WriteThroughSink:
    """File-like object that hands every write straight to the OS.

    The MCAP writer keeps the open chunk in memory and writes whole records
    (a finished chunk, its message indexes) in single calls. Passing each call
    on without a user-space buffer means that a process killed between chunks
    leaves every finished chunk in the file.
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._position = 0
        self.write_count = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        self._position += len(data)
        self.write_count += 1
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        """Nothing is buffered here."""

    def close(self) -> None:
        os.fsync(self._fd)
        os.close(self._fd)


@dataclass
class _Topic:
    name: str
    type_name: str
    channel_id: int
    qos: list[dict]
    type_hash: str
    message_count: int = 0
    sequence: int = 0


class BagWriter:
    """Write a rosbag2-compatible MCAP bag directory.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory to create. It must not exist, or be empty. The MCAP file
        inside is named ``<directory name>_0.mcap`` as rosbag2 names it.
    chunk_size : int, optional
        Uncompressed bytes a chunk collects before it is compressed and written.
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression.
    max_chunk_age_s : float or None, optional
        A chunk holding messages for longer than this (wall-clock seconds) is
        written at the next :meth:`write`; None writes chunks by size only.

    Notes
    -----
    :meth:`write` and :meth:`add_topic` may be called from several threads.
    :meth:`close` is idempotent and safe to call from a signal handler: if the
    handler interrupted a :meth:`write` in the same thread, the bag is closed as
    soon as that write returns. ``metadata.yaml`` is written at open (with no
    messages), whenever a topic is added, and on close.

    Examples
    --------
    >>> with BagWriter("run1") as bag:                      # doctest: +SKIP
    ...     bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    ...     bag.write("/joint_states", msg, log_time_ns=t_ns)
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
        max_chunk_age_s: float | None = DEFAULT_MAX_CHUNK_AGE_S,
    ) -> None:
        compressions = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        if compression not in compressions:
            raise ValueError(
                f"compression must be one of {sorted(compressions)}, got {compression!r}"
            )
        self.path = Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise FileExistsError(f"bag directory exists and is not empty: {self.path}")
        self.path.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.path / f"{self.path.name}_0.mcap"
        self._max_chunk_age_s = max_chunk_age_s
        self._lock = threading.RLock()
        self._topics: dict[str, _Topic] = {}
        self._schema_ids: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._message_count = 0
        self._chunk_messages = 0  # messages in the chunk being built
        self._chunk_opened = 0.0  # monotonic time of its first message
        self._in_write = 0
        self._close_pending = False
        self._closed = False
        self._sink = _WriteThroughSink(self.mcap_path)
        self._writer = Writer(
            self._sink, chunk_size=chunk_size, compression=compressions[compression]
        )
        self._writer.start(profile="ros2", library="cable-sim ros_node.bag (mcap-python)")
        self._write_metadata_yaml()

    # -- context manager -------------------------------------------------
    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        counts = f"{len(self._topics)} topics, {self._message_count} messages"
        return f"BagWriter({str(self.path)!r}, {counts}, {state})"

    @property
    def closed(self) -> bool:
        """Whether the bag has been closed."""
        return self._closed

    @property
    def message_count(self) -> int:
        """Number of messages written so far."""
        return self._message_count

    # -- topics ----------------------------------------------------------
    def add_topic(self, name: str, type_name: str, qos_profile: Any = None) -> None:
        """Declare a topic before writing to it.

        Parameters
        ----------
        name : str
            Topic name as recorded, e.g. ``/joint_states``.
        type_name : str
            Message type, e.g. ``sensor_msgs/msg/JointState``.
        qos_profile : rclpy.qos.QoSProfile or Mapping or list or None, optional
            The QoS the topic's publisher offers (see :func:`qos_to_dict`); a
            list records several publishers' offers. None records rmw's
            default profile.

        Raises
        ------
        ValueError
            If the topic exists with another type, or the bag is closed.
        """
        _split_type_name(type_name)
        if isinstance(qos_profile, list):
            qos = [qos_to_dict(p) for p in qos_profile]
        else:
            qos = [qos_to_dict(qos_profile)]
        with self._lock:
            if self._closed:
                raise ValueError(f"bag {self.path} is closed")
            existing = self._topics.get(name)
            if existing is not None:
                if existing.type_name != type_name:
                    raise ValueError(
                        f"topic {name!r} already has type {existing.type_name}, not {type_name}"
                    )
                return
            schema_id = self._schema_ids.get(type_name)
            if schema_id is None:
                encoding, text = _full_definition(type_name)
                if not encoding:
                    warnings.warn(
                        f"no message definition found for {type_name}; schema left empty",
                        stacklevel=2,
                    )
                schema_id = self._writer.register_schema(type_name, encoding, text.encode())
                self._schema_ids[type_name] = schema_id
            type_hash = _type_hash(type_name)
            channel_id = self._writer.register_channel(
                topic=name,
                message_encoding="cdr",
                schema_id=schema_id,
                metadata={
                    "offered_qos_profiles": _qos_yaml_string(qos),
                    "topic_type_hash": type_hash,
                },
            )
            self._topics[name] = _Topic(name, type_name, channel_id, qos, type_hash)
            self._write_metadata_yaml()

    # -- messages ----------------------------------------------------------
    def write(
        self,
        topic: str,
        data: Any,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Append one message.

        Parameters
        ----------
        topic : str
            A topic declared with :meth:`add_topic`.
        data : bytes or bytearray or memoryview or ROS message
            Serialized CDR (e.g. from a raw subscription), stored unchanged, or
            a message object of the topic's type, serialized with
            :func:`serialize_cdr`.
        log_time_ns : int
            Receive time in nanoseconds (rosbag2's ``recv_timestamp``).
        publish_time_ns : int, optional
            Send time in nanoseconds; defaults to ``log_time_ns``.

        Raises
        ------
        KeyError
            If the topic was not declared.
        TypeError
            If a message object is not of the topic's type.
        ValueError
            If the bag is closed or a time is negative.
        """
        info = self._topics.get(topic)
        if info is None:
            raise KeyError(f"topic {topic!r} was not added to bag {self.path} (add_topic first)")
        if isinstance(data, (bytes, bytearray, memoryview)):
            payload = bytes(data)
        else:
            actual = _type_name_of(data)
            if actual != info.type_name:
                raise TypeError(
                    f"topic {topic!r} has type {info.type_name}, got a {actual} message"
                )
            payload = serialize_cdr(data)
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        if log_time_ns < 0 or publish_time_ns < 0:
            raise ValueError("message times must be non-negative nanoseconds")
        with self._lock:
            # Counted before the closed check: a close() from a signal handler
            # that lands inside this block then defers instead of finishing
            # the file under the writer's feet.
            self._in_write += 1
            try:
                if self._closed:
                    raise ValueError(f"bag {self.path} is closed")
                writes_before = self._sink.write_count
                info.sequence += 1
                self._writer.add_message(
                    channel_id=info.channel_id,
                    log_time=log_time_ns,
                    data=payload,
                    publish_time=publish_time_ns,
                    sequence=info.sequence,
                )
                info.message_count += 1
                self._message_count += 1
                if self._start_ns is None or log_time_ns < self._start_ns:
                    self._start_ns = log_time_ns
                self._end_ns = max(self._end_ns, log_time_ns)
                self._after_message(writes_before)
            finally:
                self._in_write -= 1
                if self._close_pending and not self._in_write:
                    self._close_locked()

    def _after_message(self, writes_before: int) -> None:
        """Track the open chunk's age; finish it when it is too old."""
        now = time.monotonic()
        if self._sink.write_count != writes_before:
            self._chunk_messages = 0  # the writer just finished a chunk, this message in it
            return
        self._chunk_messages += 1
        if self._chunk_messages == 1:
            self._chunk_opened = now
        elif self._max_chunk_age_s is not None and now - self._chunk_opened > self._max_chunk_age_s:
            self._writer.flush()
            self._chunk_messages = 0

    # -- closing ---------------------------------------------------------
    def close(self) -> None:
        """Finish the MCAP file (summary, indexes) and write ``metadata.yaml``.

        Calling it again does nothing. Called from a signal handler that
        interrupted :meth:`write` in the same thread, it defers the close to
        the end of that write.
        """
        with self._lock:
            if self._closed:
                return
            if self._in_write:
                self._close_pending = True
                return
            self._close_locked()

    def _close_locked(self) -> None:
        self._closed = True  # first, so that a re-entrant call returns at once
        self._close_pending = False
        self._writer.add_metadata("rosbag2", {"serialized_metadata": self._metadata_yaml(False)})
        self._writer.finish()
        self._sink.close()
        self._write_metadata_yaml()

    # -- metadata ----------------------------------------------------------
    def _metadata(self) -> dict:
        start = self._start_ns or 0
        duration = self._end_ns - start if self._message_count else 0
        relative = self.mcap_path.name
        return {
            "version": ROSBAG2_METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self._message_count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [relative],
            "files": [
                {
                    "path": relative,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": self._message_count,
                }
            ],
            "custom_data": None,
            "ros_distro": ROS_DISTRO,
        }

    def _metadata_yaml(self, wrapped: bool) -> str:
        body = self._metadata()
        if wrapped:
            return "\n".join(_yaml_map({"rosbag2_bagfile_information": body}, 0)) + "\n"
        return "\n".join(_yaml_map(body, 0))

    def _write_metadata_yaml(self) -> None:
        # write-then-rename, so a reader never sees half a file
        target = self.path / "metadata.yaml"
        scratch = target.with_suffix(".yaml.tmp")
        scratch.write_text(self._metadata_yaml(True), encoding="utf-8")
        os.replace(scratch, target)
