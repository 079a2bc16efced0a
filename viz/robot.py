"""The robot in the 3-D view: link poses on the timeline, each link's shapes in its frame.

``/world/robot/<link>`` carries the link's pose (``Transform3D``, world from link) on the
timeline; ``/world/robot/<link>/<shape>`` its shapes, static, in the link frame (with
their own static ``Transform3D``: the visual's origin and mesh scale). Shapes: a mesh
file (``Asset3D``: STL, OBJ, GLB or glTF, which Rerun reads itself), a box, cylinder or
sphere, or a capsule along the link's skeleton segment. A mesh that is missing, or in a
format Rerun does not read (Collada ``.dae``), is replaced by the link's skeleton capsule,
and the recording says so once.

The robot is drawn semi-transparent (alpha :data:`ROBOT_ALPHA`) in a neutral steel grey,
so a cable routed along or through a link stays visible and no colour of the cable's scale
is mistaken for the robot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from viz.geometry import quaternions_z_to, unit

__all__ = ["MESH_FORMATS", "ROBOT_ALPHA", "ROBOT_COLOR", "RobotNotes", "log_shape", "skeleton_radius"]

ROBOT_COLOR = (170, 178, 192)
ROBOT_ALPHA = 110
#: Mesh formats Rerun's ``Asset3D`` reads.
MESH_FORMATS = (".stl", ".obj", ".glb", ".gltf")


class RobotNotes:
    """What could not be drawn as described, said once per kind of problem."""

    def __init__(self) -> None:
        self.missing: list[str] = []
        self.unsupported: list[str] = []

    def lines(self) -> list[str]:
        out = []
        if self.missing:
            out.append(f"robot: {len(self.missing)} mesh file(s) not found (first: {self.missing[0]}); "
                       "those links are drawn as capsules of their skeleton")
        if self.unsupported:
            out.append(f"robot: {len(self.unsupported)} mesh file(s) in a format Rerun does not read "
                       f"(first: {self.unsupported[0]}; it reads {', '.join(MESH_FORMATS)}); "
                       "those links are drawn as capsules of their skeleton")
        return out


def skeleton_radius(lengths: np.ndarray, tube_radius: float) -> float:
    """The radius of skeleton capsules: 4 % of the longest link, at least 1.5 cable radii."""
    longest = float(np.max(lengths, initial=0.0))
    return max(0.04 * longest, 1.5 * tube_radius, 1e-3)


def _rgba(color: np.ndarray | None) -> tuple[int, int, int, int]:
    """A URDF or marker RGBA (0..1, NaN = none) as 8-bit, with the robot's transparency."""
    if color is None or not np.all(np.isfinite(color)):
        return (*ROBOT_COLOR, ROBOT_ALPHA)
    rgb = np.rint(np.clip(color[:3], 0, 1) * 255).astype(int)
    alpha = int(round(min(float(color[3]), ROBOT_ALPHA / 255) * 255))
    return int(rgb[0]), int(rgb[1]), int(rgb[2]), alpha


def log_shape(
    rec: rr.RecordingStream,
    entity: str,
    kind: str,
    size: np.ndarray,
    *,
    origin: np.ndarray | None = None,
    mesh: str = "",
    color: np.ndarray | None = None,
    radius: float = 0.01,
    fallback_end: np.ndarray | None = None,
    notes: RobotNotes | None = None,
    static: bool = True,
) -> str:
    """Log one shape of a link at ``entity`` (in the link frame); returns what was drawn.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    entity : str
        Entity path of the shape.
    kind : str
        ``mesh``, ``box``, ``cylinder``, ``sphere`` or ``segment``.
    size : numpy.ndarray
        Shape ``(3,)``: mesh scale, box edge lengths, cylinder ``(radius, length, 0)``,
        sphere ``(radius, 0, 0)``, or the segment's end point.
    origin : numpy.ndarray, optional
        The shape's frame in the link frame, ``(4, 4)``.
    mesh : str, optional
        Mesh file (absolute path).
    color : numpy.ndarray, optional
        RGBA in [0, 1]; the robot's grey when None or NaN.
    radius : float, optional
        Capsule radius of ``segment`` shapes and of a fallback.
    fallback_end : numpy.ndarray, optional
        For a mesh that cannot be drawn: the link's skeleton end (link frame), drawn as a
        capsule from the link origin instead. Nothing is drawn without it.
    notes : RobotNotes, optional
        Collects meshes not drawn.
    static : bool, optional
        Log as static (a run's shapes never change) or at the current time (a bag's).

    Returns
    -------
    str
        ``kind``, ``"fallback"`` or ``"none"``.
    """
    rgba = _rgba(color)
    T = np.eye(4) if origin is None else np.asarray(origin, dtype=float)
    size = np.asarray(size, dtype=float)
    transform = rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3])
    fell_back = False
    if kind == "mesh":
        path = Path(mesh)
        problem = None
        if not mesh or not path.is_file():
            problem = "missing"
        elif path.suffix.lower() not in MESH_FORMATS:
            problem = "unsupported"
        if problem is None:
            rec.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3], scale=size), static=static,
                    strict=True)
            rec.log(entity, rr.Asset3D(path=path, albedo_factor=rgba), static=static, strict=True)
            return "mesh"
        if notes is not None:
            (notes.missing if problem == "missing" else notes.unsupported).append(mesh or "(no file name)")
        if fallback_end is None or not np.any(fallback_end):
            return "none"
        kind, size, transform = "segment", np.asarray(fallback_end, dtype=float), None
        fell_back = True
    if transform is not None:  # a fallback is drawn in the link frame itself
        rec.log(entity, transform, static=static, strict=True)
    if kind == "segment":
        length = float(np.linalg.norm(size))
        shape = rr.Capsules3D(lengths=[length], radii=[radius], translations=[[0.0, 0.0, 0.0]],
                              quaternions=[quaternions_z_to(unit(size))], colors=[rgba], fill_mode="solid")
    elif kind == "box":
        shape = rr.Boxes3D(half_sizes=[size / 2], colors=[rgba], fill_mode="solid")
    elif kind == "cylinder":
        shape = rr.Cylinders3D(lengths=[size[1]], radii=[size[0]], centers=[[0.0, 0.0, 0.0]], colors=[rgba],
                               fill_mode="solid")
    elif kind == "sphere":
        shape = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[rgba], fill_mode="solid")
    else:
        raise ValueError(f"unknown shape kind {kind!r}")
    rec.log(entity, shape, static=static, strict=True)
    return "fallback" if fell_back else kind
