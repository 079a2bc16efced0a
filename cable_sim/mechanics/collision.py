"""Contact shapes of a robot from its URDF's ``<collision>`` elements.

Primitives (box, cylinder, sphere, and the ``capsule`` some descriptions use) are taken as
they are; a mesh becomes the capsule fitted to its bounding box when the mesh file is
present (read with trimesh: STL, OBJ, DAE, ...): its axis along the box's longest edge, its
radius half the larger of the two others, its segment the rest of the longest edge.  A mesh
that is missing, or unreadable, gives no shape and is listed (``skipped``) so the run can
say which links have no contact geometry.
"""

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cable_sim.mechanics.robot import RobotError, rpy_matrix
from cable_sim.mechanics.visuals import resolve_mesh


@dataclass
class LinkShape:
    """A contact shape in a link's frame: kind, sizes, pose (p, R)."""

    link: str
    kind: str
    radius: float = 0.0
    length: float = 0.0
    size: tuple = (0.0, 0.0, 0.0)
    p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    source: str = ""


def _floats(text, n, default):
    if text is None:
        return np.array(default, float)
    vals = [float(v) for v in text.split()]
    if len(vals) != n:
        raise ValueError(f"{text!r} is not {n} numbers")
    return np.array(vals)


def mesh_capsule(path, scale):
    """Capsule (p, R, radius, length) fitted to a mesh's bounding box, mesh frame."""
    import trimesh
    mesh = trimesh.load(path, force="mesh")
    lo, hi = mesh.bounds * scale
    ext = hi - lo
    axis = int(np.argmax(ext))
    others = [i for i in range(3) if i != axis]
    radius = 0.5 * max(ext[others[0]], ext[others[1]])
    length = max(ext[axis] - 2 * radius, 0.0)
    R = np.eye(3)[:, [others[0], others[1], axis]]          # its z along the longest edge
    if np.linalg.det(R) < 0:
        R[:, 0] *= -1
    return 0.5 * (lo + hi), R, radius, length


def _number(g, key):
    """A geometry element's numeric attribute (ValueError naming it when absent or bad)."""
    text = g.get(key)
    if text is None:
        raise ValueError(f"<{g.tag}> has no {key}")
    v = float(text)
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"<{g.tag}> {key} = {text!r} is not a finite size >= 0")
    return v


def _collision(col, name, folder, shapes, skipped):
    """Append the LinkShape of one ``<collision>`` of link ``name`` (or why there is none)."""
    o = col.find("origin")
    p = _floats(None if o is None else o.get("xyz"), 3, [0, 0, 0])
    R = rpy_matrix(_floats(None if o is None else o.get("rpy"), 3, [0, 0, 0]))
    geo = col.find("geometry")
    if geo is None or not len(geo):
        return
    g = geo[0]
    if g.tag == "box":
        shapes.append(LinkShape(name, "box", size=tuple(_floats(g.get("size"), 3, [0] * 3)),
                                p=p, R=R, source="box"))
    elif g.tag in ("cylinder", "capsule"):
        shapes.append(LinkShape(name, g.tag, radius=_number(g, "radius"),
                                length=_number(g, "length"), p=p, R=R, source=g.tag))
    elif g.tag == "sphere":
        shapes.append(LinkShape(name, "sphere", radius=_number(g, "radius"), p=p, R=R,
                                source="sphere"))
    elif g.tag == "mesh":
        path, found = resolve_mesh(g.get("filename", ""), folder)
        if not found:
            skipped.append((name, f"mesh {g.get('filename')} not found"))
            return
        scale = _floats(g.get("scale"), 3, [1, 1, 1])
        try:
            c, Rm, radius, length = mesh_capsule(path, scale)
        except Exception as exc:  # trimesh's errors for unreadable files vary
            skipped.append((name, f"mesh {path} unreadable ({exc})"))
            return
        shapes.append(LinkShape(name, "capsule", radius=radius, length=length,
                                p=p + R @ c, R=R @ Rm, source=f"mesh {Path(path).name}"))
    else:
        skipped.append((name, f"<{g.tag}> is not a shape contact knows"))


def read_collision_shapes(urdf, links=None):
    """``(shapes, skipped)``: LinkShapes of the URDF's collisions, and the (link, reason) of
    those that give none."""
    root = ET.parse(urdf).getroot()
    folder = Path(urdf).parent
    shapes, skipped = [], []
    for link in root.findall("link"):
        name = link.get("name")
        if links and name not in links:
            continue
        for col in link.findall("collision"):
            try:
                _collision(col, name, folder, shapes, skipped)
            except (TypeError, ValueError) as exc:  # a missing or malformed attribute
                raise RobotError(f"{urdf}: link {name!r}: <collision>: {exc}") from None
    return shapes, skipped
