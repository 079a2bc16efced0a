"""Cross-key checks of a scene, run at load (and again for every variant).

Each check raises a ``SceneError`` naming the file and the key(s) at fault, so a scene that
cannot give a meaningful answer stops before any simulation starts.  What needs the built
model (URDF contents, trajectory samples against the robot's joints) is checked when the
simulation is built, which is also before the first step.
"""

import math
from pathlib import Path

from cable_sim.fatigue.methods import MEAN_STRESS_METHODS
from cable_sim.mechanics.elements.registry import INTEGRATIONS, VECTORS
from cable_sim.scene.schema import SceneError


def check_scene(sc):
    """Every cross-key check of a ``Scene``."""
    src = sc.path
    _check_kind(sc, src)
    _check_cable(sc, src)
    _check_chains(sc, src)
    _check_robot(sc, src)
    _check_trajectory(sc, src)
    check_fatigue(sc.fatigue, src)
    _check_points(sc, src)
    _check_files(sc, src)
    _check_route(sc, src)


def _norm(v):
    return math.sqrt(sum(x * x for x in v))


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _check_kind(sc, src):
    s, sv = sc.scene, sc.solver
    if s.kind == "dynamic" and not sc.has_robot:
        if s.duration <= 0:
            raise SceneError(f"{src}: scene.duration must be > 0 for a dynamic scene")
        if sv.dt > s.duration:
            raise SceneError(f"{src}: solver.dt = {sv.dt:g} s is longer than scene.duration "
                             f"= {s.duration:g} s: not one step would be taken")
    if s.duration > 0 and s.duration / sv.dt > 1e9:
        raise SceneError(f"{src}: scene.duration / solver.dt = {s.duration / sv.dt:.3g} "
                         "steps; more than 1e9 is not a run that ends")


def _directions(where, axis, width, src, keys=("axis", "width_direction")):
    a, w = (f"{where}.{k}" for k in keys)
    for name, v in ((a, axis), (w, width)):
        if _norm(v) == 0.0:
            raise SceneError(f"{src}: {name} must be a nonzero direction")
    if _norm(_cross(axis, width)) <= 1e-9 * _norm(axis) * _norm(width):
        raise SceneError(f"{src}: {w} is parallel to {a}")


def _check_cable(sc, src):
    c = sc.cable
    need = {"rectangle": ("width", "height"), "circle": ("diameter",),
            "annulus": ("diameter", "inner_diameter")}[c.section]
    for name in need:
        if getattr(c, name) <= 0:
            raise SceneError(f"{src}: cable.{name} must be > 0 for a {c.section} section")
    if c.section == "annulus" and c.inner_diameter >= c.diameter:
        raise SceneError(f"{src}: cable.inner_diameter ({c.inner_diameter:g} m) must be smaller "
                         f"than cable.diameter ({c.diameter:g} m)")
    if sc.clamp.mode == "position_axis" and not sc.has_robot:
        vecs = VECTORS[c.element]
        if "r_x" not in vecs:
            raise SceneError(f"{src}: clamp.mode = 'position_axis' holds r_x, which nodes of "
                             f"{c.element} do not carry ({', '.join(vecs)})")
        if "r_y" in vecs:
            raise SceneError(f"{src}: clamp.mode = 'position_axis' leaves the section of "
                             f"{c.element} free to shear and twist at the clamp, a mechanism "
                             "with no static equilibrium; use 'full' (or an element without "
                             "section vectors, ancf_cable)")
    if c.integration != "default" and c.integration not in INTEGRATIONS[c.element]:
        raise SceneError(f"{src}: cable.integration = {c.integration!r} is not a scheme of "
                         f"{c.element} (its schemes: {', '.join(INTEGRATIONS[c.element])})")
    nu = c.youngs_modulus / (2 * c.shear_modulus) - 1
    if not -1.0 < nu < 0.5:
        raise SceneError(f"{src}: cable.shear_modulus gives Poisson's ratio {nu:.3g}, "
                         "outside (-1, 0.5)")
    _directions("cable", c.axis, c.width_direction, src)
    if _norm(sc.clamp.axis) == 0.0:
        raise SceneError(f"{src}: clamp.axis must be a nonzero direction")
    _check_arc("cable", c.curvature, c.length, c.elements, src)


def _check_arc(where, curvature, length, elements, src):
    # an element spanning more than a quarter turn of its arc cannot represent it (its
    # reference Jacobian degenerates); say which keys to change
    if abs(curvature) * length / elements > math.pi / 2:
        raise SceneError(f"{src}: {where}.curvature = {curvature:g} 1/m bends each of the "
                         f"{elements} elements through {abs(curvature) * length / elements:.3g}"
                         f" rad (> pi/2); use more {where}.elements or a smaller curvature")


def _check_chains(sc, src):
    for i, d in enumerate(sc.cables):
        _directions(f"cables[{i}]", d.axis, d.width_direction, src)
        _check_arc(f"cables[{i}]", d.curvature, d.length, d.elements, src)
        for label in ("start", "end"):
            link = getattr(d, f"{label}_link")
            if link and link != "ground" and not sc.has_robot:
                raise SceneError(f"{src}: cables[{i}].{label}_link = {link!r}: this scene has "
                                 "no robot (only 'ground')")
    n_chains = 1 + len(sc.cables)
    for i, j in enumerate(sc.cable_joints):
        for side in ("a", "b"):
            chain = getattr(j, side)[0]
            if not 0 <= chain < n_chains:
                raise SceneError(f"{src}: cable_joints[{i}].{side}: cable index {chain} not "
                                 f"in 0..{n_chains - 1}")


def _check_robot(sc, src):
    if sc.robot.urdf and sc.links:
        raise SceneError(f"{src}: give either robot.urdf or [[links]], not both")
    names = [ln.name for ln in sc.links]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise SceneError(f"{src}: links: duplicate link name(s) {', '.join(dup)}")
    for i, ln in enumerate(sc.links):
        if ln.parent and ln.type != "fixed" and not ln.joint:
            raise SceneError(f"{src}: links[{i}].joint must name the joint of a moving link")
        if len(ln.inertia) not in (3, 6):
            raise SceneError(f"{src}: links[{i}].inertia must have 3 or 6 numbers")
        if ln.type != "fixed" and _norm(ln.axis) == 0.0:
            raise SceneError(f"{src}: links[{i}].axis must be a nonzero direction")
    if sc.scene.kind == "dynamic" and sc.has_robot and sc.scene.duration > 0:
        if sc.solver.dt > sc.scene.duration:
            raise SceneError(f"{src}: solver.dt = {sc.solver.dt:g} s is longer than "
                             f"scene.duration = {sc.scene.duration:g} s")


def _check_trajectory(sc, src):
    tr = sc.trajectory
    # a csv or a bag replaces the waypoints (so --set trajectory.csv=... runs a recording)
    if tr.csv and tr.bag:
        raise SceneError(f"{src}: give trajectory.csv or trajectory.bag, not both")
    if not tr.times:
        if tr.positions or tr.velocities:
            raise SceneError(f"{src}: trajectory.positions need trajectory.times")
        return
    n, J = len(tr.times), len(tr.joints)
    if J == 0 and any(tr.positions):
        raise SceneError(f"{src}: trajectory.joints must name the joints of the columns")
    if len(set(tr.joints)) != J:
        raise SceneError(f"{src}: trajectory.joints has duplicate names")
    for name, rows in (("positions", tr.positions), ("velocities", tr.velocities)):
        if name == "velocities" and not rows:
            continue
        if len(rows) != n:
            raise SceneError(f"{src}: trajectory.{name} has {len(rows)} rows for {n} "
                             "waypoint times")
        for i, r in enumerate(rows):
            if len(r) != J:
                raise SceneError(f"{src}: trajectory.{name}[{i}] has {len(r)} values for "
                                 f"{J} joints")
    for i in range(1, n):
        if tr.times[i] <= tr.times[i - 1]:
            raise SceneError(f"{src}: trajectory.times is not increasing at waypoint {i} "
                             f"({tr.times[i]:g} s after {tr.times[i - 1]:g} s)")


def check_fatigue(f, src):
    if not f.methods:
        raise SceneError(f"{src}: fatigue.methods is empty (give at least one, e.g. "
                         "[\"none\"])")
    if len(set(f.methods)) != len(f.methods):
        raise SceneError(f"{src}: fatigue.methods lists a method twice")
    if f.curve == "strain_life":
        if not (f.E > 0 and f.sigma_f > 0 and f.eps_f > 0):
            raise SceneError(f"{src}: fatigue.curve = 'strain_life' needs fatigue.E, "
                             "fatigue.sigma_f and fatigue.eps_f > 0")
        if not (f.b < 0 and f.c < 0):
            raise SceneError(f"{src}: fatigue.b and fatigue.c are the strain-life exponents "
                             f"and must be < 0, got b = {f.b:g}, c = {f.c:g}")
    elif f.m2 > 0 and f.Sd == 0:
        raise SceneError(f"{src}: fatigue.m2 (Haibach slope) needs an endurance limit "
                         "fatigue.Sd > 0")
    if not 0.0 < f.gamma <= 1.0 and "walker" in f.methods:
        raise SceneError(f"{src}: fatigue.gamma (Walker exponent) must be in (0, 1], got "
                         f"{f.gamma:g}")
    for m in f.methods:
        for need in MEAN_STRESS_METHODS[m]:
            if need == "sigma_f" and f.curve == "strain_life":
                continue  # the strain-life curve carries sigma_f'
            if getattr(f, need) <= 0:
                raise SceneError(f"{src}: fatigue.methods has {m!r}, which needs "
                                 f"fatigue.{need} > 0")


def _check_points(sc, src):
    c = sc.cable
    if not sc.fatigue.default_points and not sc.points:
        raise SceneError(f"{src}: fatigue.default_points = false and no [[points]]: there "
                         "is no point of interest to count")
    names = [p.name for p in sc.points]
    if len(set(names)) != len(names):
        raise SceneError(f"{src}: points: duplicate point names")
    lengths = [c.length] + [d.length for d in sc.cables]
    section = sc.section_spec
    for i, p in enumerate(sc.points):
        if p.chain >= len(lengths):
            raise SceneError(f"{src}: points[{i}].chain = {p.chain}, but the scene has "
                             f"{len(lengths)} cable(s) (0 to {len(lengths) - 1})")
        if p.s > lengths[p.chain] * (1 + 1e-12):
            raise SceneError(f"{src}: points[{i}].s = {p.s:g} m is beyond the end of cable "
                             f"{p.chain} ({lengths[p.chain]:g} m)")
        if p.angle is not None and (p.y is not None or p.z is not None):
            raise SceneError(f"{src}: points[{i}] ({p.name}): give angle or y and z, not both")
        y, z = p.y or 0.0, p.z or 0.0
        if not section.contains(y, z):
            raise SceneError(f"{src}: points[{i}] ({p.name}): (y, z) = ({y:g}, {z:g}) m is "
                             "outside the section")


def _check_files(sc, src):
    for name, path, folder_ok in (("robot.urdf", sc.robot.urdf, False),
                                  ("trajectory.csv", sc.trajectory.csv, False),
                                  ("trajectory.bag", sc.trajectory.bag, True)):
        if not path:
            continue
        p = Path(path)
        if not p.exists():
            raise SceneError(f"{src}: {name} = {path}: no such file")
        if p.is_dir() and not folder_ok:
            raise SceneError(f"{src}: {name} = {path}: is a folder, not a file")


def _check_route(sc, src):
    """``[[clips]]``, ``[[springs]]``, ``[[shapes]]``, ``[mount]``: what the file alone shows."""
    lengths = [sc.cable.length] + [d.length for d in sc.cables]
    for what, items in (("clips", sc.clips), ("springs", sc.springs)):
        names = [c.name for c in items]
        if len(set(names)) != len(names):
            raise SceneError(f"{src}: {what}: duplicate names")
        for i, c in enumerate(items):
            if c.chain >= len(lengths):
                raise SceneError(f"{src}: {what}[{i}].chain = {c.chain}, but the scene has "
                                 f"{len(lengths)} cable(s)")
            if c.s > lengths[c.chain] * (1 + 1e-12):
                raise SceneError(f"{src}: {what}[{i}].s = {c.s:g} m is beyond the end of cable "
                                 f"{c.chain} ({lengths[c.chain]:g} m)")
            if c.link not in ("ground", "world") and not sc.has_robot:
                raise SceneError(f"{src}: {what}[{i}].link = {c.link!r}: this scene has no robot "
                                 "(only 'ground')")
    for i, c in enumerate(sc.clips):
        _directions(f"clips[{i}]", c.tangent, c.width, src, keys=("tangent", "width"))
        if c.mode in ("sliding", "ring") and c.s in (0.0, lengths[c.chain]):
            raise SceneError(f"{src}: clips[{i}] ({c.name}): a sliding guide at the cable's end "
                             "lets it slide out; place it along the cable (0 < s < length)")
    held = {}
    for i, c in enumerate(sc.clips):  # a guide's s is where it holds at the mounting
        other = held.setdefault((c.chain, round(c.s, 9)), c.name)
        if other != c.name:
            raise SceneError(f"{src}: clips {other!r} and {c.name!r} hold cable {c.chain} at "
                             f"the same arc length {c.s:g} m")
    if sc.clips:
        if "attach" in sc.given and any(c.chain == 0 for c in sc.clips):
            raise SceneError(f"{src}: [[clips]] route the cable: give its ends as clips at s = 0 "
                             "and s = length, not [attach]")
        if "clamp" in sc.given and not sc.has_robot:
            raise SceneError(f"{src}: [[clips]] route the cable: give its held end as a clip, "
                             "not [clamp]")
        if sc.cables and any(d.start_link or d.end_link for d in sc.cables):
            for i, d in enumerate(sc.cables):
                if any(c.chain == i + 1 for c in sc.clips) and (d.start_link or d.end_link):
                    raise SceneError(f"{src}: cables[{i}] is routed by [[clips]]: leave its "
                                     "start_link and end_link empty")
    for i, sp in enumerate(sc.springs):
        if sp.law == "linear" and sp.free_length <= 0:
            raise SceneError(f"{src}: springs[{i}] ({sp.name}): a linear spring needs "
                             "free_length > 0 (the length at which its force is the preload)")
        if sp.max_length and sp.min_length >= sp.max_length:
            raise SceneError(f"{src}: springs[{i}] ({sp.name}): min_length must be below "
                             "max_length")
    need = {"capsule": ("radius",), "cylinder": ("radius", "length"), "sphere": ("radius",),
            "box": ()}
    for i, sh in enumerate(sc.shapes):
        for name in need[sh.kind]:
            if getattr(sh, name) <= 0:
                raise SceneError(f"{src}: shapes[{i}].{name} must be > 0 for a {sh.kind}")
        if sh.kind == "box" and min(sh.size) <= 0:
            raise SceneError(f"{src}: shapes[{i}].size must be three lengths > 0 for a box")
        if sh.link not in ("ground", "world") and not sc.has_robot:
            raise SceneError(f"{src}: shapes[{i}].link = {sh.link!r}: this scene has no robot")
    m = sc.mount
    if m.positions and len(m.positions) != len(m.joints):
        raise SceneError(f"{src}: mount.positions has {len(m.positions)} values for "
                         f"{len(m.joints)} mount.joints")
