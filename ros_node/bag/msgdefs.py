"""ROS 2 message types by name: their classes, full definitions and type hashes.

rosbag2 stores, per topic, the type's ``.msg`` text followed by every dependency as a
``====...\nMSG: pkg/Type\n<text>`` block (depth first, each type's dependencies sorted, each
type once) and the RIHS01 type description hash; both come from the installed interface
files of the ament index.
"""

from __future__ import annotations

import importlib
import json
import re
from pathlib import Path
from typing import Any

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

__all__ = ["JOINT_STATE_TYPE", "JOINT_TRAJECTORY_TYPE", "message_class"]

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
JOINT_TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
_SEPARATOR = "=" * 80 + "\n"

_TYPE_NAME_RE = re.compile(r"([A-Za-z][A-Za-z0-9_]*)/(msg/)?([A-Za-z][A-Za-z0-9_]*)")
_MSG_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string wstring".split()
)


def _split_type_name(type_name: str) -> tuple[str, str]:
    """Return ``(package, Type)`` of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    match = _TYPE_NAME_RE.fullmatch(type_name)
    if match is None:
        raise ValueError(f"not a ROS 2 message type name (pkg/msg/Type): {type_name!r}")
    return match.group(1), match.group(3)


def message_class(type_name: str) -> type:
    """Import the Python class of a ROS 2 message type such as ``std_msgs/msg/String``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (``pkg/Type`` is accepted too).

    Returns
    -------
    type
        The generated message class.

    Raises
    ------
    ValueError
        If the name is malformed or the type is not installed.
    """
    package, name = _split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"message type {type_name!r} is not installed") from exc


def _type_name_of(msg: Any) -> str:
    """Return ``pkg/msg/Type`` of a ROS 2 message object."""
    cls = type(msg)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def _interface_file(package: str, name: str, suffix: str) -> Path:
    """Path of ``share/<package>/msg/<name><suffix>`` in the ament index."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package)) / "msg" / f"{name}{suffix}"


def _msg_dependencies(text: str, package: str) -> set[str]:
    """Non-primitive field types named in ``.msg`` text, as written (``pkg/Type``)."""
    deps = set()
    for line in text.splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) < 2:
            continue
        # strip array and string bounds: "float64[3]", "Foo[<=5]", "string<=10"
        base = words[0].split("[", 1)[0].split("<=", 1)[0]
        if base in _MSG_PRIMITIVES:
            continue
        deps.add(base if "/" in base else f"{package}/{base}")
    return deps


def _idl_dependencies(text: str) -> set[str]:
    """Types included by ``.idl`` text (``#include "pkg/msg/Type.idl"``)."""
    return set(re.findall(r'^#include\s+["<]([A-Za-z0-9_/]+)\.idl[">]', text, re.MULTILINE))


def _expand_definition(name: str, suffix: str, label: str, seen: set[str], depth: int = 50) -> str:
    """Text of ``name`` followed by the blocks of its dependencies not in ``seen``."""
    if depth == 0:
        raise RecursionError(f"definition of {name} nests too deeply")
    package, short = _split_type_name(name)
    text = _interface_file(package, short, suffix).read_text(encoding="utf-8")
    deps = _msg_dependencies(text, package) if suffix == ".msg" else _idl_dependencies(text)
    parts = [text]
    for dep in sorted(deps):
        if dep not in seen:
            seen.add(dep)
            block = _expand_definition(dep, suffix, label, seen, depth - 1)
            parts.append(f"\n{_SEPARATOR}{label}: {dep}\n{block}")
    return "".join(parts)


def _full_definition(type_name: str) -> tuple[str, str]:
    """Schema encoding and full definition text of a type, as rosbag2 stores it.

    The type's own text comes first; then, depth first, every dependency not
    yet written, each preceded by a separator line and ``MSG: pkg/Type``. The
    dependencies of each type are visited in sorted order (rosbag2 keeps them in
    a ``std::set``). Where a package ships no ``.msg`` the ``.idl`` files are
    used the same way, with ``IDL:`` headers and encoding ``ros2idl``.

    Returns
    -------
    tuple of str
        ``(schema_encoding, text)``; ``("", "")`` when no definition is found.
    """
    for suffix, encoding, label in ((".msg", "ros2msg", "MSG"), (".idl", "ros2idl", "IDL")):
        try:
            text = _expand_definition(type_name, suffix, label, set())
        except (OSError, LookupError, ValueError):
            continue
        if suffix == ".idl":
            # rosbag2 heads an IDL definition with its own name as well
            text = f"{_SEPARATOR}IDL: {type_name}\n{text}"
        return encoding, text
    return "", ""


def _type_hash(type_name: str) -> str:
    """RIHS01 type description hash from the type's installed ``.json``, or ``""``."""
    package, name = _split_type_name(type_name)
    try:
        description = json.loads(_interface_file(package, name, ".json").read_text())
    except (OSError, LookupError, ValueError):
        return ""
    for entry in description.get("type_hashes", []):
        if entry.get("type_name") == f"{package}/msg/{name}":
            return entry.get("hash_string", "")
    return ""
