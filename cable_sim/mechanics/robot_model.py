"""A robot's contribution to the model: bodies, joints, drives and the frames of driven links.

A link whose joint and all ancestors' joints are driven (or fixed) is *prescribed*: it
carries no coordinates and is a moving frame for the cable's clamps and brackets
(``mode = "auto"``).  ``mode = "dynamic"`` makes every moving link a rigid body in natural
coordinates with its joint and drive as constraints (the same motion, solved; tests check
both agree).
"""

import numpy as np

from cable_sim.mechanics.bodies import NaturalBody
from cable_sim.mechanics.constraints.dot import Anchor
from cable_sim.mechanics.constraints.robot_joints import body_frame, link_joint
from cable_sim.mechanics.frames import FixedFrame
from cable_sim.mechanics.robot import KinematicsCache, LinkFrame, RobotError, forward_many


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
                undriven = [self.robot.links[n].joint for n in self._chain(name)
                            if self.robot.links[n].joint_type != "fixed"
                            and self.robot.links[n].joint not in driven]
                why = (f"the trajectory does not drive joint(s) {', '.join(undriven)}"
                       if undriven else "it is a dynamic body (robot.mode = 'dynamic')")
                raise RobotError(f"link {name!r} moves freely ({why}) but has no mass: drive "
                                 "its joint(s) or give the link mass and inertia")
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
            offset += 12
        self.n = offset - cable_n

    def _chain(self, name):
        """The link and its ancestors, root last."""
        out = []
        while name is not None:
            out.append(name)
            name = self.robot.links[name].parent
        return out

    def anchor(self, link):
        """The anchor of a link name (or 'ground'); RobotError for an unknown link."""
        if link == "ground":
            return Anchor.of_frame(FixedFrame(), "ground")
        if link not in self.anchors:
            raise RobotError(f"unknown link {link!r} (links: {', '.join(self.robot.order)})")
        return self.anchors[link]

    def kin_many(self, t):
        """``forward`` of the robot at the times ``t`` (T,) in one batch (link -> FrameState
        of (T, 3) vectors)."""
        return forward_many(self.robot, self.trajectory, t)

    def link_poses(self, q, t):
        """World pose of every link frame at a block of states (q (T, n), t (T,)), shape
        (T, L, 4, 4), in ``robot.order``.

        Prescribed links from the kinematics (one batch when the trajectory samples many
        times at once), rigid bodies from their coordinates ``q``.
        """
        t = np.asarray(t, float)
        T, order = len(t), self.robot.order
        poses = np.tile(np.eye(4), (T, len(order), 1, 1))
        many = self.kin_many(t) if self.kin.fixed else None
        for i, name in enumerate(order):
            a = self.anchors[name]
            if a.kind == "frame" and many is not None:
                poses[:, i, :3, :3], poses[:, i, :3, 3] = many[name].R, many[name].p
                continue
            for k in range(T):
                if a.kind == "frame":
                    st = self.kin(t[k])[name]
                    poses[k, i, :3, :3], poses[k, i, :3, 3] = st.R, st.p
                else:
                    poses[k, i, :3, :3] = a.rotation(q[k], t[k])
                    poses[k, i, :3, 3] = a.position(q[k], t[k])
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
