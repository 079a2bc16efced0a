"""CDR serialization (XCDR1 plain, little-endian) of ROS 2 message objects, as Fast DDS
puts them on the wire.

Encapsulation header ``00 01 00 00``, zero padding, no trailing bytes.
``rclpy.serialization.serialize_message`` is not used for writing: in the Jazzy wheels it
returns the serializer's over-estimated buffer (trailing uninitialised bytes, non-zero
padding), which strict readers such as rosbags reject as a size mismatch.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

__all__ = ["serialize_cdr"]

# rosidl BasicType name -> (struct code, size in bytes)
_BASIC_TYPES = {
    "boolean": ("?", 1),
    "octet": ("B", 1),
    "char": ("B", 1),
    "int8": ("b", 1),
    "uint8": ("B", 1),
    "int16": ("h", 2),
    "uint16": ("H", 2),
    "int32": ("i", 4),
    "uint32": ("I", 4),
    "int64": ("q", 8),
    "uint64": ("Q", 8),
    "float": ("f", 4),
    "double": ("d", 8),
    "short": ("h", 2),
    "unsigned short": ("H", 2),
    "long": ("i", 4),
    "unsigned long": ("I", 4),
    "long long": ("q", 8),
    "unsigned long long": ("Q", 8),
}


class _CdrEncoder:
    """Append CDR of rosidl message objects to a buffer.

    Rules (OMG CDR as used by ROS 2): each primitive is aligned to its own size
    (at most 8) counted from the end of the 4-byte encapsulation header; a
    string is a uint32 length including the terminating NUL, then the bytes and
    the NUL; a sequence is a uint32 count then its elements, with no alignment
    for an empty one; a fixed array is its elements alone; a nested message is
    its fields in order; an empty message is one uint8 (rosidl's placeholder
    member). Padding bytes are zero and nothing follows the last field.
    """

    def __init__(self) -> None:
        from rosidl_parser import definition

        self._d = definition
        self.buf = bytearray(b"\x00\x01\x00\x00")

    def _align(self, size: int) -> None:
        pad = -(len(self.buf) - 4) % size
        if pad:
            self.buf += bytes(pad)

    def _uint32(self, value: int) -> None:
        self._align(4)
        self.buf += struct.pack("<I", value)

    def _string(self, value: str) -> None:
        data = value.encode("utf-8")
        self._uint32(len(data) + 1)
        self.buf += data
        self.buf.append(0)

    def _basic(self, typename: str, value: Any) -> None:
        if typename == "octet":
            self.buf += bytes(value)
            return
        if typename == "char" and isinstance(value, str):
            value = ord(value)
        code, size = _basic_code(typename)
        self._align(size)
        self.buf += struct.pack("<" + code, value)

    def _basic_many(self, typename: str, values: Any) -> None:
        if typename == "octet":
            # rclpy holds byte[] as a list of 1-byte bytes objects
            self.buf += b"".join(values) if isinstance(values, list) else bytes(values)
            return
        if typename == "char" and values and isinstance(values[0], str):
            values = [ord(v) for v in values]
        code, size = _basic_code(typename)
        self._align(size)
        self.buf += np.asarray(values, dtype=np.dtype("<" + code)).tobytes()

    def message(self, msg: Any) -> None:
        """Append the fields of ``msg`` in declaration order."""
        names = list(msg.get_fields_and_field_types())
        if not names:
            self.buf.append(0)
            return
        for name, slot_type in zip(names, type(msg).SLOT_TYPES, strict=True):
            self._value(slot_type, getattr(msg, name))

    def _value(self, slot_type: Any, value: Any) -> None:
        d = self._d
        if isinstance(slot_type, d.BasicType):
            self._basic(slot_type.typename, value)
        elif isinstance(slot_type, d.AbstractWString):
            raise NotImplementedError("wstring fields are not supported")
        elif isinstance(slot_type, d.AbstractString):
            self._string(value)
        elif isinstance(slot_type, d.NamespacedType):
            self.message(value)
        elif isinstance(slot_type, d.Array):
            self._elements(slot_type.value_type, value)
        elif isinstance(slot_type, d.AbstractSequence):
            self._uint32(len(value))
            if len(value):
                self._elements(slot_type.value_type, value)
        else:
            raise NotImplementedError(f"unsupported field type {slot_type!r}")

    def _elements(self, value_type: Any, values: Any) -> None:
        if isinstance(value_type, self._d.BasicType):
            self._basic_many(value_type.typename, values)
        else:
            for value in values:
                self._value(value_type, value)


def _basic_code(typename: str) -> tuple[str, int]:
    try:
        return _BASIC_TYPES[typename]
    except KeyError:
        raise NotImplementedError(f"unsupported primitive type {typename!r}") from None


def serialize_cdr(msg: Any) -> bytes:
    """Serialize a ROS 2 message object to CDR bytes as they travel on the wire.

    The result equals what a Fast DDS publisher sends (and what a raw
    subscription receives): little-endian plain CDR with a 4-byte
    encapsulation header, zero padding and no trailing bytes.

    Parameters
    ----------
    msg : object
        An instance of a generated ROS 2 message class (``wstring`` fields are
        not supported).

    Returns
    -------
    bytes
        The serialized message.
    """
    encoder = _CdrEncoder()
    encoder.message(msg)
    return bytes(encoder.buf)
