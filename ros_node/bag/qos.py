"""QoS profiles and metadata in rosbag2's YAML form (yaml-cpp's block style)."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import Any

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import yaml  # noqa: E402  (PyYAML ships with rclpy; used to read YAML only)

__all__ = ["DEFAULT_QOS", "SENSOR_DATA_QOS", "qos_to_dict"]

_NS = 1_000_000_000

_QOS_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")


def _qos_dict(history: str, depth: int, reliability: str, durability: str) -> dict:
    zero = {"sec": 0, "nsec": 0}
    return {
        "history": history,
        "depth": depth,
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(zero),
        "lifespan": dict(zero),
        "liveliness": "system_default",
        "liveliness_lease_duration": dict(zero),
        "avoid_ros_namespace_conventions": False,
    }


#: rmw's default profile (what ``create_publisher(..., 10)`` offers).
DEFAULT_QOS = _qos_dict("keep_last", 10, "reliable", "volatile")
#: rmw's sensor-data profile (best effort, depth 5).
SENSOR_DATA_QOS = _qos_dict("keep_last", 5, "best_effort", "volatile")


def qos_to_dict(profile: Any = None) -> dict:
    """Convert a QoS profile to the mapping rosbag2 stores for an offered profile.

    Parameters
    ----------
    profile : rclpy.qos.QoSProfile or Mapping or None
        An rclpy profile; a mapping already in rosbag2 form (missing keys are
        taken from the rmw default); or None for the rmw default profile
        (keep last 10, reliable, volatile).

    Returns
    -------
    dict
        Keys ``history, depth, reliability, durability, deadline, lifespan,
        liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions``
        with policies as rmw's lower-case names (``keep_last``, ``best_effort``,
        ...) and durations as ``{"sec": s, "nsec": ns}``.
    """
    result = json.loads(json.dumps(DEFAULT_QOS))
    if profile is None:
        return result
    if isinstance(profile, Mapping):
        unknown = set(profile) - set(result)
        if unknown:
            raise ValueError(f"unknown QoS keys: {sorted(unknown)}")
        result.update(profile)
        return result
    for key in ("history", "reliability", "durability", "liveliness"):
        result[key] = getattr(profile, key).name.lower()
    result["depth"] = int(profile.depth)
    for key in _QOS_DURATIONS:
        sec, nsec = divmod(int(getattr(profile, key).nanoseconds), _NS)
        result[key] = {"sec": sec, "nsec": nsec}
    result["avoid_ros_namespace_conventions"] = bool(profile.avoid_ros_namespace_conventions)
    return result


# --------------------------------------------------------------------------
# YAML output in yaml-cpp's block style (what rosbag2 writes)
# --------------------------------------------------------------------------

_PLAIN_SCALAR_RE = re.compile(r"[A-Za-z_/][A-Za-z0-9_/.\-]*")
_YAML_WORDS = frozenset("true false yes no on off null y n".split())


def _yaml_scalar(value: Any) -> str:
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if _PLAIN_SCALAR_RE.fullmatch(text) and text.lower() not in _YAML_WORDS:
        return text
    return json.dumps(text)  # a JSON string is a valid double-quoted YAML scalar


def _yaml_map(mapping: Mapping, indent: int) -> list[str]:
    pad = " " * indent
    lines = []
    for key, value in mapping.items():
        if isinstance(value, Mapping) and value:
            lines.append(f"{pad}{key}:")
            lines += _yaml_map(value, indent + 2)
        elif isinstance(value, list):
            lines.append(f"{pad}{key}:")
            lines += _yaml_list(value, indent + 2) if value else [f"{pad}  []"]
        elif isinstance(value, Mapping):
            lines.append(f"{pad}{key}: {{}}")
        else:
            lines.append(f"{pad}{key}: {_yaml_scalar(value)}")
    return lines


def _yaml_list(items: list, indent: int) -> list[str]:
    lines = []
    for item in items:
        if isinstance(item, Mapping) and item:
            body = _yaml_map(item, indent + 2)
            body[0] = " " * indent + "- " + body[0][indent + 2 :]
            lines += body
        else:
            lines.append(" " * indent + "- " + _yaml_scalar(item))
    return lines


def _qos_yaml_string(profiles: list[dict]) -> str:
    """The ``offered_qos_profiles`` string of an MCAP channel (yaml-cpp ``Dump``)."""
    return "\n".join(_yaml_list(profiles, 0)) if profiles else "[]"


def _parse_qos_profiles(value: Any) -> list[dict]:
    """Offered QoS profiles from metadata: a YAML string (v<=8, MCAP) or a list (v9)."""
    if isinstance(value, str):
        value = yaml.safe_load(value) if value.strip() else []
    return [dict(p) for p in value or [] if isinstance(p, Mapping)]
