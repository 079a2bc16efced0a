"""Building a dress pack from a scene: the route's clips and guides, retraction springs,
held joints, and the twist check (the build's part for ``[[clips]]``, ``[[springs]]``,
``[mount]``; ``runs.build`` calls it, ``runs.mounting`` solves the mounting).

How the need for twist is detected (``needs_twist``): for every pair of consecutive holds
along a chain that fix the section (``fixed`` clips), the relative rotation of their hold
frames is followed over the trajectory (``TWIST_SAMPLES`` instants); its twist about the
cable's tangent at the second hold (swing-twist decomposition) changing by more than
``TWIST_LIMIT`` from the installation means the robot twists the cable there.  An element
without a twist coordinate (``ancf_cable``) cannot represent that, so such a scene is
refused with the hold pair, the angle and the element to use.  (Clamps and brackets that
turn about the cable's axis are ``runs.twist``'s check.)
"""

import math
from dataclasses import dataclass, field

import numpy as np

from cable_sim.mechanics.constraints.clips import clip_at
from cable_sim.mechanics.constraints.dot import Anchor, Role
from cable_sim.mechanics.constraints.sliding import SlideCoordinate, SlidingGuide
from cable_sim.mechanics.forces.springs import RetractionSpring
from cable_sim.mechanics.frames import FixedFrame
from cable_sim.mechanics.routing import (ElementMaps, MountFrame, RelativeMountFrame,
                                         align_shape, hold_rotation, twist_angle)
from cable_sim.scene import SceneError

#: Twist between consecutive fixed holds beyond which a cable element needs torsion, rad.
TWIST_LIMIT = math.radians(5.0)
TWIST_SAMPLES = 200
#: Contact points within this many thicknesses of a fixed or swivel clip (along the cable)
#: are left out: the clip's own geometry holds the cable there (a bracket sits on the
#: link's surface).
HOLD_CLEARANCE = 3.0
GROUND = ("ground", "world")


@dataclass
class Route:
    """The route's parts of a model and the mounting's (``runs.mounting``)."""

    clips: list = field(default_factory=list)          # ClipConstraint or SlidingGuide
    guides: list = field(default_factory=list)         # SlidingGuide
    slides: list = field(default_factory=list)         # SlideCoordinate parts
    springs: list = field(default_factory=list)        # RetractionSpring
    mount_constraints: list = field(default_factory=list)
    slide_q0: list = field(default_factory=list)
    targets: dict = field(default_factory=dict)        # clip name -> (p, R) world at t = 0
    notices: list = field(default_factory=list)


def held_joints(scene, robot, names):
    """``(joints, values)`` the trajectory leaves undriven and their installation values;
    a SceneError naming them when ``robot.undriven = "error"``.  Only joints whose child
    carries no mass, itself and the links beyond it: a link with mass on an undriven joint
    is a free rigid body (a pendulum), as before."""
    stray = [jn for jn in scene.mount.joints if jn not in robot.joint_names or jn in names]
    if stray:
        raise SceneError(f"{scene.path}: mount.joints names {', '.join(map(repr, stray))}: "
                         "not a robot joint, or one the trajectory drives (joints: "
                         f"{', '.join(robot.joint_names)})")
    free = [jn for jn in _massless_joints(robot) if jn not in names]
    if not free:
        return [], []
    if scene.robot.undriven == "error":
        raise SceneError(f"{scene.path}: the trajectory does not drive joint(s) "
                         f"{', '.join(free)} (it drives {', '.join(names) or 'none'}); give "
                         "their motion, or set robot.undriven = 'hold' to hold them")
    given = _installed_values(scene)
    return free, [given.get(jn, 0.0) for jn in free]


def holdable_joints(scene, robot):
    """Joint -> installation value of every joint a live sample may leave out: those whose
    child carries no mass (``held_joints``' rule; none when ``robot.undriven = "error"``)."""
    if scene.robot.undriven == "error":
        return {}
    given = _installed_values(scene)
    return {jn: given.get(jn, 0.0) for jn in _massless_joints(robot)}


def _massless_joints(robot):
    """Joints whose child link, and every link beyond it, carries no mass."""
    return [jn for jn in robot.joint_names if _subtree_mass(robot, robot.joints[jn]) == 0.0]


def _installed_values(scene):
    """``mount.joints`` -> their installation values, rad or m (0 without ``positions``)."""
    m = scene.mount
    return {jn: float(v) for jn, v in zip(m.joints, m.positions or [0.0] * len(m.joints))}


def _subtree_mass(robot, link):
    """Mass of a link and every link beyond it, kg."""
    return robot.links[link].mass + sum(_subtree_mass(robot, ch) for ch in robot.children(link))


def hold_notice(joints, values):
    """The one-line notice for held joints."""
    vals = ", ".join(f"{j} = {v:g}" for j, v in zip(joints, values))
    return (f"joints {', '.join(joints)} have no motion in the trajectory: held at their "
            f"installation values ({vals}; mount.joints, mount.positions)")


def link_pose(robot, traj, link, t=0.0):
    """World pose (p, R) of a link (or the ground) at ``t``."""
    if link in GROUND or robot is None:
        return np.zeros(3), np.eye(3)
    q, qd, qdd = traj(t)
    st = robot.forward(dict(zip(traj.names, q)))[link]
    return st.p, st.R


def clip_targets(scene, robot, traj):
    """Clip name -> world pose (p, R) of its hold at the installation (t = 0)."""
    out = {}
    for i, c in enumerate(scene.clips):
        if robot is not None and c.link not in GROUND and c.link not in robot.links:
            raise SceneError(f"{scene.path}: clips[{i}].link = {c.link!r}: no such link "
                             f"(links: {', '.join(robot.order)})")
        p, R = link_pose(robot, traj, c.link)
        out[c.name] = (p + R @ np.asarray(c.position, float),
                       R @ hold_rotation(c.tangent, c.width))
    return out


def aligned_chains(scene, chains, targets):
    """Chain shapes laid out from each chain's first clip (``mount.align``)."""
    if not scene.mount.align:
        return chains
    out = list(chains)
    for k in range(len(chains)):
        on = sorted((c for c in scene.clips if c.chain == k), key=lambda c: c.s)
        if on:
            p, R = targets[on[0].name]
            out[k] = align_shape(chains[k], on[0].s, p, R)
    return out


def needs_twist(scene, robot, traj, targets):
    """A message when the robot twists the cable between fixed holds (module docstring)."""
    if robot is None or traj is None:
        return None
    fixed = [c for c in scene.clips if c.mode == "fixed"]
    times = np.linspace(0.0, traj.duration, TWIST_SAMPLES)
    for k in range(1 + len(scene.cables)):
        on = sorted((c for c in fixed if c.chain == k), key=lambda c: c.s)
        for a, b in zip(on, on[1:]):
            Ra0 = targets[a.name][1]
            Rb0 = targets[b.name][1]
            rel0 = Ra0.T @ Rb0
            worst = 0.0
            for t in times:
                Ra = link_pose(robot, traj, a.link, t)[1] @ hold_rotation(a.tangent, a.width)
                Rb = link_pose(robot, traj, b.link, t)[1] @ hold_rotation(b.tangent, b.width)
                change = rel0.T @ (Ra.T @ Rb)
                worst = max(worst, abs(twist_angle(change, np.array([1.0, 0.0, 0.0]))))
            if worst > TWIST_LIMIT:
                return (f"the motion twists the cable between clips {a.name!r} and {b.name!r} "
                        f"by up to {math.degrees(worst):.0f} degrees about its axis, which "
                        f"{scene.cable.element} cannot represent (no twist coordinate); use "
                        "cable.element = 'ancf3333' (or 'ancf3243'), or a 'swivel' clip")
    return None


def _anchor(scene, parts, link, where):
    if link in GROUND:
        return Anchor.of_frame(FixedFrame(), "ground")
    if parts is None:
        raise SceneError(f"{scene.path}: {where} = {link!r}: this scene has no robot")
    try:
        return parts.anchor(link)
    except Exception as exc:  # RobotError: unknown link
        raise SceneError(f"{scene.path}: {where} = {link!r}: {exc}") from None


def mount_frames(scene, cable, maps, q0, targets):
    """Clip name -> its mounting path: the first clip of a chain moves on a line and a
    geodesic from its manufactured pose to the route's; each next one relative to the
    previous (``routing.RelativeMountFrame``)."""
    out = {}
    for k in range(1 + len(scene.cables)):
        on = sorted((c for c in scene.clips if c.chain == k), key=lambda c: c.s)
        prev = None
        for c in on:
            _, T, W, H = cable.shapes[k].frames(np.array([c.s]))
            e, xi = cable.locate(k, c.s)
            p0, R0 = maps.vector(q0, e, xi, "r"), np.column_stack([T[0], W[0], H[0]])
            p1, R1 = targets[c.name]
            if prev is None:
                out[c.name] = MountFrame(p0, R0, p1, R1)
            else:
                a, (pa0, Ra0), (pa1, Ra1) = prev
                out[c.name] = RelativeMountFrame(out[a.name], Ra0.T @ (p0 - pa0), Ra0.T @ R0,
                                                 Ra1.T @ (p1 - pa1), Ra1.T @ R1, c.s - a.s)
            prev = (c, (p0, R0), (p1, R1))
    return out


def build_route(scene, cable, parts, q0, offset, targets):
    """The route of a routed scene: clips, guides with their arc-length coordinates (from
    ``offset`` on), springs, and the mounting's constraints."""
    route = Route(targets=dict(targets))
    maps = ElementMaps(cable)
    src = scene.path
    frames = mount_frames(scene, cable, maps, q0, targets)
    for i, c in enumerate(scene.clips):
        anchor = _anchor(scene, parts, c.link, f"clips[{i}].link")
        R_local = hold_rotation(c.tangent, c.width)
        link = None if c.link in GROUND else c.link
        mount_anchor = Anchor.of_frame(frames[c.name], f"mount:{c.name}")
        if c.mode in ("sliding", "ring"):
            if anchor.kind != "frame":
                raise SceneError(f"{src}: clips[{i}] ({c.name}): a sliding guide needs a "
                                 f"prescribed link; {c.link!r} is a dynamic body")
            part = SlideCoordinate(f"{c.name}.s", offset)
            guide = SlidingGuide(maps, c.chain, offset, anchor.frame, c.position, R_local,
                                 c.name, link, align=c.mode == "sliding")
            route.slides.append(part)
            route.guides.append(guide)
            route.clips.append(guide)
            route.slide_q0.append(c.s)
            route.mount_constraints += [
                clip_at(mount_anchor, cable, maps, c.chain, c.s, np.zeros(3), np.eye(3),
                        "swivel" if c.mode == "sliding" else "pinned", f"mount:{c.name}"),
                CoordinateLock(offset, c.s, f"mount:{c.name}.s")]
            offset += 1
            continue
        route.clips.append(clip_at(anchor, cable, maps, c.chain, c.s, c.position, R_local,
                                   c.mode, c.name, link))
        route.mount_constraints.append(clip_at(mount_anchor, cable, maps, c.chain, c.s,
                                               np.zeros(3), np.eye(3), c.mode, f"mount:{c.name}"))
    for i, sp in enumerate(scene.springs):
        anchor = _anchor(scene, parts, sp.link, f"springs[{i}].link")
        e, xi = cable.locate(sp.chain, sp.s)
        route.springs.append(RetractionSpring(
            sp.name, anchor.point(np.asarray(sp.position, float)), maps.cols(e),
            maps.matrix(maps.weights(e, xi, "r")), sp.law, sp.stiffness, sp.preload,
            sp.free_length, sp.min_length, sp.max_length, sp.stop_stiffness, sp.damping,
            None if sp.link in GROUND else sp.link))
    return route


class CoordinateLock:
    """One coordinate held at a value (a sliding guide's arc length while mounting)."""

    linear = True
    constant_B = True
    m = 1

    def __init__(self, index, value, name):
        self.cols = np.array([index], int)
        self.value, self.name = float(value), name
        self.names = [name]
        self.role = Role("hold")
        self._B = np.ones((1, 1))

    def linear_rows(self, t):
        """``(B, g)``."""
        return self._B, np.array([self.value])

    def phi(self, q, t):
        """The coordinate's offset from its value."""
        return np.array([q[self.cols[0]] - self.value])

    def jac(self, q, t):
        """Constant."""
        return self._B

    def gamma(self, q, v, t):
        """Zero."""
        return np.zeros(1)

    def hess(self, q, t, lam):
        """Linear."""
        return None


class FrozenTime:
    """A constraint evaluated at a fixed time whatever time it is asked at (the robot's
    joints during mounting, whose continuation parameter is passed as the time)."""

    def __init__(self, con, t=0.0):
        self.con, self.t = con, t
        self.linear, self.m, self.name = con.linear, con.m, con.name
        self.names, self.role = con.names, con.role
        self.constant_B = getattr(con, "constant_B", False)
        self.moving_cols = getattr(con, "moving_cols", False)

    @property
    def cols(self):
        """The wrapped constraint's columns."""
        return self.con.cols

    def phi(self, q, t):
        return self.con.phi(q, self.t)

    def jac(self, q, t):
        return self.con.jac(q, self.t)

    def gamma(self, q, v, t):
        return self.con.gamma(q, v, self.t)

    def hess(self, q, t, lam):
        return self.con.hess(q, self.t, lam)

    def linear_rows(self, t):
        return self.con.linear_rows(self.t)



def build_contact(scene, cable, parts, robot, kernels):
    """The contact force element of ``[contact]`` (shapes of ``[[shapes]]`` and, with
    ``contact.urdf``, the URDF's collisions), its shapes' names, and notices; ``kernels``
    the run's ("numba" or "numpy", ``solver.kernels`` resolved)."""
    from cable_sim.mechanics.collision import read_collision_shapes
    from cable_sim.mechanics.forces.contact import ContactShape, PenaltyContact
    from cable_sim.mechanics.robot import rpy_matrix
    from cable_sim.runs.checks import thickness
    ct = scene.contact
    shapes, notices = [], []
    for i, sh in enumerate(scene.shapes):
        anchor = _anchor(scene, parts, sh.link, f"shapes[{i}].link")
        if anchor.kind != "frame":
            raise SceneError(f"{scene.path}: shapes[{i}].link = {sh.link!r} is a dynamic body; "
                             "contact shapes need a prescribed link")
        shapes.append(ContactShape(sh.kind, sh.radius, sh.length, sh.size, anchor.frame,
                                   sh.position, rpy_matrix(sh.rpy),
                                   None if sh.link in GROUND else sh.link, f"shape{i}"))
    known = parts.robot.links if parts is not None else {}
    unknown = [ln for ln in ct.links if ln not in known]
    if unknown:
        raise SceneError(f"{scene.path}: contact.links names unknown link(s) "
                         f"{', '.join(map(repr, unknown))} (links: "
                         f"{', '.join(parts.robot.order) if parts is not None else 'none'})")
    if ct.urdf and scene.robot.urdf:
        found, skipped = read_collision_shapes(scene.robot.urdf, set(ct.links) or None)
        for k, ls in enumerate(found):
            anchor = parts.anchor(ls.link)
            if anchor.kind != "frame":
                continue
            shapes.append(ContactShape(ls.kind, ls.radius, ls.length, ls.size, anchor.frame,
                                       ls.p, ls.R, ls.link, f"{ls.link}:{ls.source}"))
        if skipped:
            notices.append("no contact shape for " + "; ".join(f"{a} ({b})" for a, b in skipped))
    if not shapes:
        raise SceneError(f"{scene.path}: contact.enabled but no shapes: give [[shapes]] or a "
                         "URDF with <collision> elements")
    radius = 0.5 * thickness(scene)
    held = [(c.chain, c.s) for c in scene.clips if c.mode in ("fixed", "swivel")]

    def near_holds(chain, s):
        out = np.zeros(len(s), bool)
        for k, sh in held:
            out |= (chain == k) & (np.abs(s - sh) < HOLD_CLEARANCE * 2 * radius)
        return out
    # points by length, not by element: the patch where the cable rests on a link is a few
    # radii long, and 3 points per 0.1 m element moved the KR16 bracket's axial force 9 N
    # (of 53 N pressing on the wrist) against 32 elements'
    points = max(ct.points, int(np.ceil(cable.element.lengths.max() / (ct.spacing or radius)
                                        - 1e-9)))
    fe = PenaltyContact(cable, ElementMaps(cable), shapes, radius, ct.stiffness, ct.damping,
                        ct.friction, ct.slip_velocity, points, kernels,
                        exclude=near_holds if held else None)
    return fe, notices
