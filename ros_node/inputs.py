"""Joint states off the wire: the fields the model needs, read straight from the CDR bytes.

``rclpy.serialization.deserialize_message`` builds a Python message object per sample
(about 40 us); the node needs only the stamp, the names and the positions, which
:func:`parse_joint_state` reads from the serialized bytes with ``struct`` and one numpy
view (about 5 us). Anything it does not expect (big-endian encapsulation, a truncated
message) falls back to ``deserialize_message``, so every valid message is read.
"""

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["JointSample", "parse_joint_state", "stamp_of"]

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")


@dataclass(frozen=True)
class JointSample:
    """One joint state as the node uses it.

    Attributes
    ----------
    sec, nanosec : int
        Header stamp, exactly as sent (0, 0: unset).
    names : list of str
    positions : ndarray, shape (n,)
    """

    sec: int
    nanosec: int
    names: list
    positions: np.ndarray

    @property
    def stamped(self):
        """Whether the header stamp is set."""
        return self.sec != 0 or self.nanosec != 0


def _string(data, off):
    off += -(off - 4) % 4
    (n,) = _U32.unpack_from(data, off)
    off += 4
    if n == 0 or off + n > len(data):
        raise ValueError("bad string")
    return data[off: off + n - 1].decode("utf-8"), off + n


def _parse_cdr(data):
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        raise ValueError("not little-endian plain CDR")
    sec, nanosec = _STAMP.unpack_from(data, 4)
    _, off = _string(data, 12)                      # header.frame_id
    off += -(off - 4) % 4
    (count,) = _U32.unpack_from(data, off)
    off += 4
    if count > len(data):
        raise ValueError("bad name count")
    names = []
    for _ in range(count):
        name, off = _string(data, off)
        names.append(name)
    off += -(off - 4) % 4
    (n,) = _U32.unpack_from(data, off)
    off += 4
    if n:
        off += -(off - 4) % 8
    if off + 8 * n > len(data):
        raise ValueError("truncated positions")
    positions = np.frombuffer(data, "<f8", n, off).copy()
    return JointSample(sec, nanosec, names, positions)


def parse_joint_state(data):
    """A :class:`JointSample` from a serialized ``sensor_msgs/msg/JointState``."""
    try:
        return _parse_cdr(bytes(data))
    except (ValueError, struct.error, UnicodeDecodeError):
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import JointState

        msg = deserialize_message(bytes(data), JointState)
        return JointSample(msg.header.stamp.sec, msg.header.stamp.nanosec, list(msg.name),
                           np.asarray(msg.position, float))


def stamp_of(ns):
    """``(sec, nanosec)`` of an integer time in nanoseconds."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return sec, nanosec
