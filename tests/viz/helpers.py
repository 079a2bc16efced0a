"""Shared pieces of the replay tests: the paper robot as a URDF scene with visuals, meshes.

The scene is the paper scene's robot and cable (``scenes/paper_robot.toml``) described by
``data/arm.urdf`` instead of ``[[links]]``, one repeat of the motion at dt = 2 ms (2000
steps), with frames at every output step.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"
REPO = Path(__file__).parents[2]

SCENE = """
[scene]
kind = "dynamic"
description = "Paper robot from a URDF with visuals"
gravity = [0.0, 0.0, -9.81]
[cable]
length = 0.3
elements = 3
width = 0.02
height = 0.02
density = 4200.0
youngs_modulus = 4.0e8
shear_modulus = 2.0e8
damping = 0.005
origin = [-0.05, 0.0, 0.5]
axis = [1.0, 0.0, 0.0]
[robot]
urdf = "urdf/arm.urdf"
[trajectory]
joints = ["joint_1"]
times = [0.0, 1.0, 2.0, 3.0, 4.0]
positions = [[0.0], [0.3], [0.6], [0.3], [0.0]]
repeat = 1
[attach]
start_link = "base"
start_mode = "clamp"
end_link = "arm"
end_mode = "bracket"
[solver]
dt = 2.0e-3
rho_inf = 0.8
error_estimate = "none"
[fatigue]
quantity = "abs_max_principal"
stress_factor = 7.3125
m = 11.06
Sc = 90.0e6
Nc = 1.0e7
Su = 230.0e6
methods = ["goodman", "none"]
default_points = false
""" + "".join(f"""[[points]]
name = "elem{k + 1}_{side}"
s = {s}
angle = {angle}
""" for k, s in enumerate((0.0, 0.15, 0.25))
             for side, angle in (("top", 0.0), ("bottom", 3.141592653589793)))


def write_stl(path: Path, size: float = 0.1) -> None:
    """An ASCII STL cube of edge ``size`` centred on the origin (12 triangles)."""
    h = size / 2
    corners = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    lines = ["solid cube"]
    for a, b, c in faces:
        n = np.cross(corners[b] - corners[a], corners[c] - corners[a])
        n /= np.linalg.norm(n)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"]
        lines += [f"vertex {p[0]} {p[1]} {p[2]}" for p in (corners[a], corners[b], corners[c])]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid cube")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def write_urdf_scene(root: Path) -> Path:
    """The URDF (in a package folder ``cable_viz_test``), its mesh and the scene; the scene's path."""
    package = root / "cable_viz_test"
    (package / "urdf").mkdir(parents=True)
    shutil.copy(DATA / "arm.urdf", package / "urdf" / "arm.urdf")
    write_stl(package / "meshes" / "tool.stl")
    scene = package / "arm_scene.toml"
    scene.write_text(SCENE)
    return scene
