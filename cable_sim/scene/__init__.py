"""Scenes: TOML files with SI units, checked once at load into frozen per-section specs.

``load_scene(path, overrides)`` returns a :class:`Scene`; ``variant(scene, changes)`` makes a
checked variant (study rungs, calibration trials, error-estimate companions, node settings).
An unknown, missing, ill-typed or inconsistent key is a ``SceneError`` naming the file and key.
"""

from cable_sim.scene.load import file_keys, load_scene, parse_override, read_toml, to_dict, variant
from cable_sim.scene.schema import SceneError
from cable_sim.scene.sections import (SECTIONS, AttachSpec, CableJointSpec, CableSpec, ChainSpec,
                                      ClampSpec, FatigueSpec, LinkSpec, LoadSpec, PointSpec,
                                      RobotSpec, Scene, SceneSpec, SolverSpec, TrajectorySpec)

__all__ = ["SECTIONS", "AttachSpec", "CableJointSpec", "CableSpec", "ChainSpec", "ClampSpec",
           "FatigueSpec", "LinkSpec", "LoadSpec", "PointSpec", "RobotSpec", "Scene",
           "SceneError", "SceneSpec", "SolverSpec", "TrajectorySpec", "file_keys",
           "load_scene", "parse_override", "read_toml", "to_dict", "variant"]
