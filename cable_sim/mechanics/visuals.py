"""The drawn shape of a robot: URDF ``<visual>`` geometry, read for the replay.

Standalone (numpy and the standard library's XML parser only): the simulation never needs
it; ``cable_sim.runs.frames.FrameRecorder`` stores what it returns in ``frames.npz`` and
``viz`` draws it.

Each ``<visual>`` of a ``<link>`` gives one :class:`Visual`: its geometry (``mesh``,
``box``, ``cylinder`` or ``sphere``; anything else is skipped, and named in
:attr:`Visuals.skipped`), its ``<origin>`` in the link frame as a 4 x 4 transform
(URDF: translation ``xyz``, rotation ``Rz(yaw) Ry(pitch) Rx(roll)``), and its colour
(``<material><color rgba>``, inline or a top-level material referred to by name).

Mesh file names are resolved to absolute paths:

* ``package://PKG/REST``: the URDF's own folder and its ancestors first (a folder named
  ``PKG``, or holding a folder ``PKG``: a URDF usually lives inside the package that holds
  its meshes), then every folder of ``ROS_PACKAGE_PATH`` (``DIR/PKG/REST``, or
  ``DIR/REST`` when ``DIR`` is named ``PKG``), then ``PREFIX/share/PKG/REST`` for every
  ``AMENT_PREFIX_PATH`` prefix; the first file that exists wins;
* ``file:///ABS`` and absolute paths as they are; relative paths against the URDF's folder.

A mesh that cannot be found keeps its name as written and ``found = False``; the replay
then draws the link's skeleton instead (and says so).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

__all__ = ["Visual", "Visuals", "read_visuals", "resolve_mesh", "rpy_transform"]

#: The geometry kinds read; a URDF ``<geometry>`` holds exactly one of them.
KINDS = ("mesh", "box", "cylinder", "sphere")


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a link.

    Attributes
    ----------
    link : str
        The link it belongs to.
    kind : str
        ``mesh``, ``box``, ``cylinder`` or ``sphere``.
    origin : numpy.ndarray
        Shape ``(4, 4)``: the geometry's frame in the link frame.
    size : numpy.ndarray
        Shape ``(3,)``, m: box ``(x, y, z)`` edge lengths; cylinder ``(radius, length, 0)``
        (centred on the origin, axis along its z); sphere ``(radius, 0, 0)``; mesh the
        ``scale`` factors (1 each by default).
    mesh : str
        Mesh: the resolved absolute path, or the name as written when ``found`` is False;
        "" for the other kinds.
    found : bool
        Whether the mesh file exists (True for the other kinds).
    color : numpy.ndarray
        Shape ``(4,)``, RGBA in [0, 1]; NaN when the URDF gives none.
    """

    link: str
    kind: str
    origin: np.ndarray
    size: np.ndarray
    mesh: str = ""
    found: bool = True
    color: np.ndarray = field(default_factory=lambda: np.full(4, np.nan))


@dataclass
class Visuals:
    """What :func:`read_visuals` found: the visuals, and the ``<visual>`` elements skipped."""

    visuals: list[Visual]
    skipped: list[str] = field(default_factory=list)


def rpy_transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4 x 4 transform of a URDF ``<origin>``: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, then ``xyz``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    T[:3, 3] = [float(v) for v in xyz]
    return T


def _numbers(text: str | None, count: int, default: tuple, where: str) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise ValueError(f"{where}: {text!r} is not {count} numbers") from None
    if len(values) != count:
        raise ValueError(f"{where}: {text!r} is not {count} numbers")
    return np.array(values)


def _package_roots(package: str, urdf_dir: Path) -> list[Path]:
    """Folders that may be the root of ``package``, in search order (see the module docstring)."""
    roots = []
    for folder in (urdf_dir, *urdf_dir.parents):
        if folder.name == package:
            roots.append(folder)
        roots.append(folder / package)
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            base = Path(entry)
            roots += [base] if base.name == package else []
            roots.append(base / package)
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            roots.append(Path(prefix) / "share" / package)
    return roots


def resolve_mesh(name: str, urdf_dir: str | os.PathLike) -> tuple[str, bool]:
    """The absolute path of a mesh file name from a URDF, and whether the file exists.

    Parameters
    ----------
    name : str
        ``package://PKG/REST``, ``file:///ABS``, an absolute or a relative path.
    urdf_dir : str or os.PathLike
        The URDF's folder.

    Returns
    -------
    tuple of (str, bool)
        The path (or ``name`` unchanged when no candidate exists) and whether it exists.
    """
    urdf_dir = Path(urdf_dir).resolve()
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].partition("/")
        for root in _package_roots(package, urdf_dir):
            candidate = root / unquote(rest)
            if candidate.is_file():
                return str(candidate.resolve()), True
        return name, False
    if name.startswith("file://"):
        candidate = Path(unquote(urlparse(name).path))
    else:
        candidate = Path(name) if Path(name).is_absolute() else urdf_dir / name
    if candidate.is_file():
        return str(candidate.resolve()), True
    return name, False


def _color(material: ET.Element | None, named: dict[str, np.ndarray], where: str) -> np.ndarray:
    if material is None:
        return np.full(4, np.nan)
    color = material.find("color")
    if color is not None and color.get("rgba"):
        return np.clip(_numbers(color.get("rgba"), 4, (), f"{where} material color rgba"), 0.0, 1.0)
    return named.get(material.get("name", ""), np.full(4, np.nan))


def _visual(link: str, element: ET.Element, urdf_dir: Path, named: dict, where: str) -> Visual | str:
    """The Visual of one ``<visual>`` element, or the reason it is skipped."""
    geometry = element.find("geometry")
    shape = None if geometry is None else next((g for g in geometry if g.tag in KINDS), None)
    if shape is None:
        tags = ", ".join(g.tag for g in geometry) if geometry is not None else "no <geometry>"
        return f"{where}: geometry {tags or '(empty)'} is not one of {', '.join(KINDS)}"
    origin_el = element.find("origin")
    origin = rpy_transform(
        _numbers(None if origin_el is None else origin_el.get("xyz"), 3, (0, 0, 0), f"{where} origin xyz"),
        _numbers(None if origin_el is None else origin_el.get("rpy"), 3, (0, 0, 0), f"{where} origin rpy"),
    )
    color = _color(element.find("material"), named, where)
    kind = shape.tag
    if kind == "mesh":
        filename = shape.get("filename")
        if not filename:
            return f"{where}: <mesh> without a filename"
        path, found = resolve_mesh(filename, urdf_dir)
        scale = _numbers(shape.get("scale"), 3, (1, 1, 1), f"{where} mesh scale")
        return Visual(link, kind, origin, scale, path, found, color)
    if kind == "box":
        size = _numbers(shape.get("size"), 3, None, f"{where} box size") if shape.get("size") else None
        if size is None:
            return f"{where}: <box> without a size"
    elif kind == "cylinder":
        size = np.array([float(shape.get("radius", "nan")), float(shape.get("length", "nan")), 0.0])
    else:
        size = np.array([float(shape.get("radius", "nan")), 0.0, 0.0])
    if not np.all(np.isfinite(size)) or np.any(size < 0):
        return f"{where}: <{kind}> needs non-negative sizes"
    return Visual(link, kind, origin, size, "", True, color)


def read_visuals(urdf: str | os.PathLike) -> Visuals:
    """The ``<visual>`` geometry of every link of a URDF file, in document order.

    Parameters
    ----------
    urdf : str or os.PathLike
        The URDF file.

    Returns
    -------
    Visuals

    Raises
    ------
    ValueError
        If the file cannot be read or parsed, or a number in a visual is malformed (the
        message names the file and the link).
    """
    urdf = Path(urdf)
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ValueError(f"{urdf}: cannot read the URDF ({exc})") from None
    named = {}
    for material in root.findall("material"):
        color = material.find("color")
        if material.get("name") and color is not None and color.get("rgba"):
            named[material.get("name")] = np.clip(
                _numbers(color.get("rgba"), 4, (), f"{urdf}: material {material.get('name')!r}"), 0.0, 1.0)
    out = Visuals([])
    for link in root.findall("link"):
        name = link.get("name", "")
        for i, element in enumerate(link.findall("visual")):
            got = _visual(name, element, urdf.parent, named, f"{urdf}: link {name!r} visual {i}")
            if isinstance(got, str):
                out.skipped.append(got)
            else:
                out.visuals.append(got)
    return out
