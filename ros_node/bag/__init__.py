"""rosbag2-compatible MCAP bags: writing, reading, joint trajectories.

A bag is what ``ros2 bag record -s mcap`` of ROS 2 Jazzy leaves behind: a
directory holding ``<name>_0.mcap`` and ``metadata.yaml``. The layout follows
rosbag2 (``rosbag2_storage`` metadata version 9 and the ``rosbag2_storage_mcap``
plugin) and the MCAP ``ros2`` profile:

- MCAP profile ``ros2``; one schema per message type, encoding ``ros2msg``,
  holding the type's ``.msg`` text followed by every dependency as a
  ``====...\\nMSG: pkg/Type\\n<text>`` block, ordered as rosbag2 orders them
  (depth first, dependencies of each type sorted, each type once);
- one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (a YAML string) and ``topic_type_hash`` (RIHS01);
- chunked, compressed chunks (zstd by default) with message indexes, and a
  summary written on close; a ``rosbag2`` metadata record carries the same
  metadata as ``metadata.yaml``.

Messages are stored as CDR exactly as a DDS middleware puts them on the wire:
encapsulation header ``00 01 00 00`` (little-endian plain CDR), zero padding,
no trailing bytes. :func:`serialize_cdr` produces that from a message object.
``rclpy.serialization.serialize_message`` is not used for writing: in the
Jazzy wheels it returns the serializer's over-estimated buffer (trailing
uninitialised bytes, non-zero padding), which strict readers such as rosbags
reject as a size mismatch.

Durability: the MCAP file is written through to the operating system record by
record (no user-space buffer), so when the writing process dies without
:meth:`BagWriter.close` everything up to the last finished chunk is on disk;
:func:`read_messages` recovers it by scanning the file.
"""

from ros_node.bag.cdr import serialize_cdr
from ros_node.bag.joints import JointSamples, read_joint_samples, write_trajectory_bag
from ros_node.bag.msgdefs import (
    JOINT_STATE_TYPE,
    JOINT_TRAJECTORY_TYPE,
    _full_definition,
    message_class,
)
from ros_node.bag.qos import DEFAULT_QOS, SENSOR_DATA_QOS, qos_to_dict
from ros_node.bag.reader import TopicInfo, list_topics, read_messages, read_raw_messages
from ros_node.bag.writer import BagWriter

__all__ = [
    "DEFAULT_QOS",
    "JOINT_STATE_TYPE",
    "JOINT_TRAJECTORY_TYPE",
    "SENSOR_DATA_QOS",
    "BagWriter",
    "JointSamples",
    "TopicInfo",
    "_full_definition",
    "list_topics",
    "message_class",
    "qos_to_dict",
    "read_joint_samples",
    "read_messages",
    "read_raw_messages",
    "serialize_cdr",
    "write_trajectory_bag",
]
