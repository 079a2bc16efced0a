"""Robots from URDF files: links, joints, inertials and limits (visual geometry is read by
``cable_sim.visuals`` for the replay).

Every malformed element is a ``RobotError`` naming the file and the link or joint.
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cable_sim.mechanics.robot import Link, Robot, RobotError, rpy_matrix

JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic")


def _vector(path, where, el, attr, default, n=3):
    """``n`` finite numbers of attribute ``attr`` of ``el`` (default when absent)."""
    if el is None or el.get(attr) is None:
        return np.array(default, float)
    text = el.get(attr)
    try:
        vals = [float(x) for x in text.split()]
    except ValueError:
        raise RobotError(f"{path}: {where}: {attr}={text!r} is not {n} numbers") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise RobotError(f"{path}: {where}: {attr}={text!r} must be {n} finite numbers")
    return np.array(vals)


def _number(path, where, el, attr, default=None, required=False):
    text = None if el is None else el.get(attr)
    if text is None:
        if required:
            raise RobotError(f"{path}: {where} has no {attr} value")
        return default
    try:
        v = float(text)
    except ValueError:
        raise RobotError(f"{path}: {where}: {attr}={text!r} is not a number") from None
    if not math.isfinite(v):
        raise RobotError(f"{path}: {where}: {attr}={text!r} is not finite")
    return v


def read_urdf_root(path):
    """The parsed ``<robot>`` element of a URDF file (RobotError naming the file)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise RobotError(f"{path}: no such URDF file") from None
    except IsADirectoryError:
        raise RobotError(f"{path}: is a folder, not a URDF file") from None
    except ET.ParseError as exc:
        raise RobotError(f"{path}: not valid XML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotError(f"{path}: cannot read the URDF file ({exc})") from None
    if root.tag != "robot":
        raise RobotError(f"{path}: the root element is <{root.tag}>, not <robot>")
    return root


def load_urdf(path, base_origin=(0.0, 0.0, 0.0)):
    """A Robot from a URDF file (links, joints, inertials, limits)."""
    path = Path(path)
    root = read_urdf_root(path)
    links = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise RobotError(f"{path}: a <link> has no name")
        if name in links:
            raise RobotError(f"{path}: link {name!r} is defined twice")
        where = f"link {name!r}"
        inert = el.find("inertial")
        mass, com, inertia, given = 0.0, np.zeros(3), np.zeros((3, 3)), False
        if inert is not None:
            given = True
            o = inert.find("origin")
            com = _vector(path, f"{where} <inertial><origin>", o, "xyz", [0.0, 0.0, 0.0])
            Ro = rpy_matrix(_vector(path, f"{where} <inertial><origin>", o, "rpy",
                                    [0.0, 0.0, 0.0]))
            m = inert.find("mass")
            if m is not None:
                mass = _number(path, f"{where} <mass>", m, "value", required=True)
                if mass < 0:
                    raise RobotError(f"{path}: {where}: <mass value> must be >= 0, got {mass:g}")
            i = inert.find("inertia")
            if i is not None:
                g = lambda k: _number(path, f"{where} <inertia>", i, k, 0.0)
                inertia = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")],
                                    [g("ixz"), g("iyz"), g("izz")]])
                inertia = Ro @ inertia @ Ro.T
        links[name] = dict(name=name, mass=mass, com=com, inertia=inertia, inertial_given=given)
    for el in root.findall("joint"):
        jn, jt = el.get("name"), el.get("type")
        where = f"joint {jn!r}"
        if jt not in JOINT_TYPES:
            raise RobotError(f"{path}: {where} has unsupported type {jt!r} (supported: "
                             f"{', '.join(JOINT_TYPES)})")
        ends = {}
        for tag in ("parent", "child"):
            e = el.find(tag)
            if e is None or not e.get("link"):
                raise RobotError(f"{path}: {where} has no <{tag} link=...>")
            if e.get("link") not in links:
                raise RobotError(f"{path}: {where}: <{tag}> names unknown link {e.get('link')!r}")
            ends[tag] = e.get("link")
        if "parent" in links[ends["child"]]:
            raise RobotError(f"{path}: link {ends['child']!r} is the child of two joints")
        o = el.find("origin")
        lim = el.find("limit")
        lw = f"{where} <limit>"
        links[ends["child"]].update(
            parent=ends["parent"], joint=jn, joint_type=jt,
            origin=_vector(path, f"{where} <origin>", o, "xyz", [0.0, 0.0, 0.0]),
            rpy=_vector(path, f"{where} <origin>", o, "rpy", [0.0, 0.0, 0.0]),
            axis=_vector(path, f"{where} <axis>", el.find("axis"), "xyz", [1.0, 0.0, 0.0]),
            velocity_limit=_number(path, lw, lim, "velocity") or None,
            effort_limit=_number(path, lw, lim, "effort") or None,
            lower=_number(path, lw, lim, "lower") if jt in ("revolute", "prismatic") else None,
            upper=_number(path, lw, lim, "upper") if jt in ("revolute", "prismatic") else None)
    try:
        return Robot([Link(**d) for d in links.values()], base_origin)
    except RobotError as exc:
        raise RobotError(f"{path}: {exc}") from None
