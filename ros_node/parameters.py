"""The node's parameters: declared with descriptors, validated once, kept as a frozen spec.

All are read-only (read at start-up). ``robot_description`` takes a URDF string as
``robot_state_publisher`` does; it replaces the scene's ``robot.urdf`` (a scene with
inline ``[[links]]`` cannot take one).
"""

import math
from dataclasses import dataclass

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

__all__ = ["ConfigError", "NodeConfig", "declare_parameters", "joint_map"]


class ConfigError(ValueError):
    """A bad parameter or scene; the message says which and why (exit status 2)."""


@dataclass(frozen=True)
class NodeConfig:
    """The validated parameters (see the README's parameter table)."""

    scene: str
    overrides: tuple
    joint_names: tuple
    publish_rate: float
    max_gap: float
    strain_scale: float
    record: str
    frame_id: str
    state_file: str
    save_period: float
    warn_life_h: float
    error_life_h: float
    acceleration_limit: float
    robot_description: str


def _declare(node, name, default, description, dynamic=False):
    desc = ParameterDescriptor(description=description, read_only=True,
                               dynamic_typing=dynamic)
    try:
        return node.declare_parameter(name, default, desc).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ConfigError(f"parameter {name!r}: {exc}") from None


def _number(node, name, default, description, positive=True):
    value = _declare(node, name, default, description, dynamic=True)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"parameter {name!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (value <= 0 if positive else value < 0):
        raise ConfigError(f"parameter {name!r} must be {'> 0' if positive else '>= 0'}, "
                          f"got {value:g}")
    return value


def _strings(node, name, description):
    value = _declare(node, name, [], description, dynamic=True)
    if value is None or (isinstance(value, (list, tuple, bytes)) and len(value) == 0):
        return ()
    if not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)):
        raise ConfigError(f"parameter {name!r} must be a string array, got {value!r}")
    return tuple(v for v in value if v)  # [""]: a YAML file's typed empty list


def declare_parameters(node):
    """Declare every parameter on ``node`` and return the validated ``NodeConfig``."""
    scene = _declare(node, "scene", "", "Scene file (TOML) of the robot and cable; required")
    cfg = NodeConfig(
        scene=scene,
        overrides=_strings(node, "set", "Scene overrides 'dotted.key=value', as cable-sim "
                           "--set (e.g. ['trajectory.repeat=1'])"),
        joint_names=_strings(node, "joint_names", "Joint name map 'robot_name:scene_name' "
                             "per joint whose names differ"),
        publish_rate=_number(node, "publish_rate", 20.0, "Most often the cable/* outputs "
                             "are published, Hz"),
        max_gap=_number(node, "max_gap", 0.5, "Longest interval between joint samples that "
                        "the motion is interpolated over, s; a longer one (confirmed by the "
                        "next sample) restarts the cable, damage kept"),
        strain_scale=_number(node, "strain_scale", 0.0, "Strain drawn fully red/blue in "
                             "cable/markers; 0: the largest |strain| so far", positive=False),
        record=_declare(node, "record", "", "Bag directory to record inputs and outputs to "
                        "(must not exist, or be empty); empty: no recording"),
        frame_id=_declare(node, "frame_id", "world", "Frame of every output's coordinates "
                          "(the scene's world frame)"),
        state_file=_declare(node, "state_file", "", "JSON file holding the damage, residue "
                            "and operating time: loaded at start, saved every save_period "
                            "and on shutdown; empty: none"),
        save_period=_number(node, "save_period", 60.0, "Seconds between state saves"),
        warn_life_h=_number(node, "warn_life_h", 1000.0, "Remaining life below which "
                            "/diagnostics fatigue is WARN, h", positive=False),
        error_life_h=_number(node, "error_life_h", 100.0, "Remaining life below which "
                             "/diagnostics fatigue is ERROR, h", positive=False),
        acceleration_limit=_number(node, "acceleration_limit", 0.0, "Joint acceleration "
                                   "beyond which a sample is rejected, rad/s^2 (0: none)",
                                   positive=False),
        robot_description=_declare(node, "robot_description", "", "URDF of the robot (as "
                                   "robot_state_publisher takes it); replaces the scene's "
                                   "robot.urdf"),
    )
    if not cfg.scene:
        raise ConfigError("parameter 'scene' is required: pass --ros-args -p "
                          "scene:=path/to/scene.toml")
    if cfg.error_life_h > cfg.warn_life_h:
        raise ConfigError(f"parameter 'error_life_h' ({cfg.error_life_h:g}) must not exceed "
                          f"'warn_life_h' ({cfg.warn_life_h:g})")
    if not cfg.frame_id:
        raise ConfigError("parameter 'frame_id' must not be empty")
    return cfg


def joint_map(pairs, scene_joints):
    """``{robot_name: scene_name}`` from the ``joint_names`` parameter's pairs."""
    out = {}
    for pair in pairs:
        src, sep, dst = pair.partition(":")
        if not (sep and src and dst):
            raise ConfigError(f"parameter 'joint_names': {pair!r} is not "
                              "'robot_name:scene_name'")
        if dst not in scene_joints:
            raise ConfigError(f"parameter 'joint_names': {pair!r} maps to {dst!r}, which is "
                              f"not a joint of the scene ({', '.join(scene_joints)})")
        if src in out:
            raise ConfigError(f"parameter 'joint_names': {src!r} is mapped twice")
        out[src] = dst
    return out
