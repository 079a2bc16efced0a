"""Scene sections for robots, trajectories and cable attachments, and the robot build.

A robot scene has ``[[links]]`` (or ``robot.urdf``), a ``[trajectory]`` and ``[attach]``.
A link whose joint and all ancestors' joints are driven (or fixed) is *prescribed*: it
carries no coordinates and is a moving frame for the cable's bracket joint
(``robot.mode = "auto"``).  ``robot.mode = "dynamic"`` makes every moving link a rigid body
with its joint and drive as constraints (the same motion, solved; tests check both agree).
"""

from pathlib import Path

import numpy as np

from cable_sim.bodies import NaturalBody
from cable_sim.frames import FixedFrame
from cable_sim.joints import Anchor, NodeClamp, body_frame, bracket, link_joint
from cable_sim.robot import Link, LinkFrame, KinematicsCache, Robot, RobotError, load_urdf
from cable_sim.scene import SCHEMA, TABLE_ARRAYS, SceneError, _k
from cable_sim.trajectory import Trajectory, TrajectoryError, read_csv, validate_samples

SCHEMA["robot"] = {
    "urdf": _k("str", "", "URDF file describing the robot (relative to the scene file)"),
    "mode": _k("str", "auto", "driven links as moving frames (auto) or as rigid bodies",
               ("auto", "dynamic")),
    "base_origin": _k("vec3", [0.0, 0.0, 0.0], "world position of the root link, m"),
}
TABLE_ARRAYS["links"] = {
    "name": _k("str", None, "link name"),
    "parent": _k("str", "", "parent link ('' for the root)"),
    "joint": _k("str", "", "name of the joint to the parent"),
    "type": _k("str", "fixed", "joint type", ("fixed", "revolute", "continuous", "prismatic")),
    "origin": _k("vec3", [0.0, 0.0, 0.0], "joint origin in the parent link frame, m"),
    "rpy": _k("vec3", [0.0, 0.0, 0.0], "joint frame roll-pitch-yaw in the parent frame, rad"),
    "axis": _k("vec3", [0.0, 0.0, 1.0], "joint axis in the joint frame"),
    "mass": _k("float", 0.0, "kg"),
    "com": _k("vec3", [0.0, 0.0, 0.0], "centre of mass in the link frame, m"),
    "inertia": _k("list", [0.0, 0.0, 0.0], "about the com, link axes: [Ixx, Iyy, Izz] or "
                  "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2"),
    "velocity_limit": _k("float", 0.0, "joint velocity limit (0: none), rad/s or m/s"),
    "draw_to": _k("vec3", [0.0, 0.0, 0.0], "end of the link's drawn segment, link frame, m"),
}
SCHEMA["trajectory"] = {
    "joints": _k("list", [], "joint names of the columns"),
    "times": _k("list", [], "waypoint times, s"),
    "positions": _k("list", [], "one list of joint positions per waypoint, rad or m"),
    "velocities": _k("list", [], "optional waypoint velocities (same shape)"),
    "csv": _k("str", "", "CSV file t,<joint names...> (relative to the scene file)"),
    "bag": _k("str", "", "rosbag2 folder or .mcap with the trajectory"),
    "topic": _k("str", "joint_trajectory", "topic of the trajectory in the bag"),
    "interpolation": _k("str", "quintic", "C2 interpolation", ("quintic", "cubic")),
    "repeat": _k("int", 1, "number of repeats of the motion cycle", positive=True),
}
SCHEMA["attach"] = {
    "start_link": _k("str", "ground", "link (or ground) holding the cable's first node"),
    "start_mode": _k("str", "clamp", "clamp (12 coordinates) or bracket (Eq. 9, 6 DOF)",
                     ("clamp", "bracket")),
    "end_link": _k("str", "", "link holding the last node ('' leaves it free)"),
    "end_mode": _k("str", "bracket", "clamp or bracket", ("clamp", "bracket")),
}


def _inertia(vals, where):
    v = [float(x) for x in vals]
    if len(v) == 3:
        return np.diag(v)
    if len(v) == 6:
        ixx, iyy, izz, ixy, ixz, iyz = v
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    raise RobotError(f"{where}.inertia must have 3 or 6 numbers")


def scene_dir(scene):
    """The folder of the scene file (relative paths in a scene are relative to it)."""
    return Path(scene["_path"]).parent


def make_robot(scene):
    """The scene's Robot (inline ``[[links]]`` or ``robot.urdf``), or None."""
    src = scene["_path"]
    base = scene["robot"]["base_origin"]
    if scene["robot"]["urdf"]:
        if scene["links"]:
            raise SceneError(f"{src}: give either robot.urdf or [[links]], not both")
        try:
            return load_urdf(scene_dir(scene) / scene["robot"]["urdf"], base)
        except RobotError as exc:
            raise SceneError(f"{src}: {exc}") from None
    if not scene["links"]:
        return None
    links = []
    for i, d in enumerate(scene["links"]):
        where = f"links[{i}]"
        if not d["name"]:
            raise SceneError(f"{src}: {where}.name is missing")
        try:
            ln = Link(name=d["name"], parent=d["parent"] or None, joint=d["joint"] or None,
                      joint_type=d["type"], origin=d["origin"], rpy=d["rpy"], axis=d["axis"],
                      mass=d["mass"], com=d["com"], inertia=_inertia(d["inertia"], where),
                      velocity_limit=d["velocity_limit"] or None,
                      length_hint=np.asarray(d["draw_to"], float))
        except RobotError as exc:
            raise SceneError(f"{src}: {where}: {exc}") from None
        if ln.parent and ln.joint_type != "fixed" and not ln.joint:
            raise SceneError(f"{src}: {where}.joint must name the joint of a moving link")
        links.append(ln)
    try:
        return Robot(links, base)
    except RobotError as exc:
        raise SceneError(f"{src}: {exc}") from None


def make_trajectory(scene, robot, samples=None):
    """The scene's Trajectory, validated against the robot (TrajectoryError on bad data).

    ``samples`` (t, names, positions, velocities) overrides the scene's own waypoints
    (a trajectory from a ROS message or a bag).
    """
    tr = scene["trajectory"]
    src = scene["_path"]
    vel = None
    if samples is not None:
        t, names, P, vel = samples
        where = "trajectory"
    elif tr["bag"]:
        from_bag = _read_bag(scene_dir(scene) / tr["bag"], tr["topic"])
        t, names, P, vel = from_bag
        where = f"{tr['bag']}:{tr['topic']}"
    elif tr["csv"]:
        t, names, P = read_csv(scene_dir(scene) / tr["csv"])
        where = tr["csv"]
    else:
        t, names, P = tr["times"], list(tr["joints"]), tr["positions"]
        if tr["velocities"]:
            vel = np.asarray(tr["velocities"], float)
        where = f"{src} [trajectory]"
        try:
            P = np.asarray(P, float).reshape(len(t), len(names)) if len(t) else np.zeros((0, 0))
        except (ValueError, TypeError):
            raise TrajectoryError(f"{where}: positions must be one list of {len(names)} "
                                  f"numbers per waypoint") from None
    validate_samples(t, list(names), P, vel, known_joints=set(robot.joint_names),
                     velocity_limits=robot.velocity_limits(), source=where)
    return Trajectory(list(names), np.asarray(t, float), np.asarray(P, float), vel,
                      tr["interpolation"], tr["repeat"])


def _read_bag(path, topic):
    """Joint samples from a bag (imports ros_node lazily: cable_sim never needs rclpy)."""
    from ros_node.bag import read_joint_samples  # noqa: WPS433 - optional integration
    s = read_joint_samples(path, topic)
    return s.t, list(s.names), s.positions, s.velocities


class RobotParts:
    """The robot's contribution to a model: bodies, constraints, frames, reaction outputs."""

    def __init__(self, robot, trajectory, gravity, mode, cable_n):
        self.robot, self.trajectory = robot, trajectory
        self.gravity = np.asarray(gravity, float)
        self.kin = KinematicsCache(robot, trajectory)
        driven = set(trajectory.names)
        self.prescribed = {}
        for name in robot.order:
            ln = robot.links[name]
            if ln.parent is None:
                self.prescribed[name] = True
            elif mode == "dynamic":
                self.prescribed[name] = False
            else:
                own = ln.joint_type == "fixed" or ln.joint in driven
                self.prescribed[name] = own and self.prescribed[ln.parent]
        self.bodies, self.constraints, self.anchors = [], [], {}
        self.joint_cons = {}
        states0 = self.kin(0.0)
        self.q0_parts, self.v0_parts = [], []
        offset = cable_n
        for name in robot.order:
            ln = robot.links[name]
            if self.prescribed[name]:
                self.anchors[name] = Anchor.of_frame(LinkFrame(robot, name, trajectory,
                                                               cache=self.kin), name)
                continue
            if ln.mass <= 0:
                raise SceneError(f"link {name!r} moves but has no mass: give it mass and "
                                 "inertia (or drive its joint)")
            body = NaturalBody(name, ln.mass, ln.inertia, offset=offset)
            self.bodies.append(body)
            st = states0[name]
            self.q0_parts.append(NaturalBody.coordinates(st.p + st.R @ ln.com, st.R))
            self.v0_parts.append(NaturalBody.velocities(
                st.v + np.cross(st.w, st.R @ ln.com), st.w, st.R))
            self.anchors[name] = Anchor.of_body(body, ln.com, name)
            self.constraints.append(body_frame(offset, f"{name}.frame"))
            drive = None
            if ln.joint in driven:
                k = trajectory.names.index(ln.joint)
                drive = lambda t, k=k: tuple(float(x[k]) for x in trajectory(t))
            con = link_joint(self.anchors[ln.parent], self.anchors[name], ln.joint_type,
                             ln.origin, ln.R_origin, ln.axis, drive, name=ln.joint or name)
            self.constraints.append(con)
            self.joint_cons[ln.joint or name] = con
            offset += 12
        self.n = offset - cable_n

    def anchor(self, link, src):
        """The anchor of a link name (or 'ground')."""
        if link == "ground":
            return Anchor.of_frame(FixedFrame(), "ground")
        if link not in self.anchors:
            raise SceneError(f"{src}: attach names unknown link {link!r} (links: "
                             f"{', '.join(self.robot.order)})")
        return self.anchors[link]

    def link_poses(self, q, t):
        """World pose of every link frame, shape (L, 4, 4), in ``robot.order``.

        Prescribed links from the kinematics, rigid bodies from their coordinates ``q``.
        """
        states = self.kin(t)
        poses = np.tile(np.eye(4), (len(self.robot.order), 1, 1))
        for i, name in enumerate(self.robot.order):
            a = self.anchors[name]
            if a.kind == "frame":
                poses[i, :3, :3], poses[i, :3, 3] = states[name].R, states[name].p
            else:
                poses[i, :3, :3], poses[i, :3, 3] = a.rotation(q, t), a.position(q, t)
        return poses

    def link_segments(self, q, t):
        """World start/end points of every link's drawn segment, shape (L, 2, 3)."""
        states = self.kin(t)
        segs = []
        for name in self.robot.order:
            ln = self.robot.links[name]
            a = self.anchors[name]
            if a.kind == "frame":
                st = states[name]
                p, R = st.p, st.R
            else:
                R = a.rotation(q, t)
                p = a.position(q, t)
            end = ln.length_hint if ln.length_hint is not None else np.zeros(3)
            segs.append([p, p + R @ end])
        return np.array(segs)


def attach_constraints(scene, parts, cable, q0):
    """Constraints holding the cable's ends (clamp or bracket) to links or the ground."""
    at = scene["attach"]
    src = scene["_path"]
    cons = []
    first, count = cable.chains[0]          # [attach] is about the first cable, [cable]
    ends = [("start", 12 * first, at["start_link"], at["start_mode"])]
    if at["end_link"]:
        ends.append(("end", 12 * (first + count - 1), at["end_link"], at["end_mode"]))
    for label, off, link, mode in ends:
        anchor = parts.anchor(link, src) if parts else Anchor.of_frame(FixedFrame(), "ground")
        cons.append(attach_end(anchor, off, mode, f"{label}_{mode}", q0, link,
                               f"{src}: attach.{label}_mode"))
    return cons


def attach_end(anchor, off, mode, name, q0, link, where):
    """A clamp (12 coordinates, prescribed anchors only) or a bracket of the node at ``off``."""
    if mode == "clamp":
        if anchor.kind != "frame":
            raise SceneError(f"{where} = 'clamp' needs a prescribed link; use 'bracket' for "
                             f"the dynamic link {link!r}")
        con = NodeClamp(off, q0[off: off + 12], anchor.frame, 0.0, "full", name)
    else:
        con = bracket(anchor, off, q0, 0.0, name)
    con.attach_link, con.attach_node = link, off
    return con
