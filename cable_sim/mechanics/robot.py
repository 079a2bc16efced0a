"""Robots as kinematic trees: links, joints, forward kinematics, inverse dynamics, URDF.

Conventions follow URDF: a joint's ``origin`` (xyz, roll-pitch-yaw) places the child
frame in the parent frame at zero joint position; ``axis`` is in the child (joint) frame;
revolute and continuous joints rotate about it (rad), prismatic joints slide along it (m).
The root link is fixed to the world at ``base_origin``.  All kinematic outputs are in the
world frame.
"""

from dataclasses import dataclass, field

import numpy as np

from cable_sim.io.errors import InputError
from cable_sim.mechanics.frames import FrameState, axis_angle, cross
from cable_sim.mechanics.trajectory import Trajectory


class RobotError(InputError):
    """A malformed robot description; the message names the link, joint or file."""


def rpy_matrix(rpy):
    """Rotation from roll-pitch-yaw (URDF: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r, p, y = rpy
    return (axis_angle(np.array([0.0, 0.0, 1.0]), y) @ axis_angle(np.array([0.0, 1.0, 0.0]), p)
            @ axis_angle(np.array([1.0, 0.0, 0.0]), r))


@dataclass
class Link:
    """A rigid link and the joint that connects it to its parent."""

    name: str
    parent: str = None
    joint: str = None            # joint name
    joint_type: str = "fixed"    # fixed | revolute | continuous | prismatic
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # at com, link axes
    velocity_limit: float = None
    length_hint: np.ndarray = None   # drawing: link segment end in link frame
    effort_limit: float = None       # N m (N for prismatic joints)
    lower: float = None              # position limits, rad or m
    upper: float = None
    inertial_given: bool = True      # False: the description has no <inertial>

    def __post_init__(self):
        self.origin = np.asarray(self.origin, float)
        self.rpy = np.asarray(self.rpy, float)
        ax = np.asarray(self.axis, float)
        if self.joint_type != "fixed":
            nrm = np.linalg.norm(ax)
            if nrm == 0:
                raise RobotError(f"joint {self.joint!r}: zero axis")
            if not np.all(np.isfinite(ax)):
                raise RobotError(f"joint {self.joint!r}: axis {ax.tolist()} is not finite")
            ax = ax / nrm
        self.axis = ax
        self.com = np.asarray(self.com, float)
        self.inertia = np.asarray(self.inertia, float)
        self.R_origin = rpy_matrix(self.rpy)


class Robot:
    """A kinematic tree of links (the root first).

    Parameters
    ----------
    links : list of Link
    base_origin : 3-vector
        World position of the root link's frame, m.
    """

    def __init__(self, links, base_origin=(0.0, 0.0, 0.0)):
        self.links = {}
        for ln in links:
            if ln.name in self.links:
                raise RobotError(f"duplicate link {ln.name!r}")
            self.links[ln.name] = ln
        roots = [ln for ln in links if ln.parent is None]
        if not roots and links:
            raise RobotError("the links form a loop: every link has a parent")
        if len(roots) != 1:
            raise RobotError(f"a robot needs exactly one root link, found "
                             f"{[r.name for r in roots]}")
        self.root = roots[0].name
        for ln in links:
            if ln.parent is not None and ln.parent not in self.links:
                raise RobotError(f"link {ln.name!r}: unknown parent {ln.parent!r}")
        # Topological order so parents come before children.
        order, seen = [], set()
        def visit(name, depth=0):
            if depth > len(links):
                raise RobotError("the robot's links form a loop")
            ln = self.links[name]
            if ln.parent is not None and ln.parent not in seen:
                visit(ln.parent, depth + 1)
            if name not in seen:
                seen.add(name)
                order.append(name)
        for ln in links:
            visit(ln.name)
        self.order = order
        self.base_origin = np.asarray(base_origin, float)
        self.joints = {ln.joint: ln.name for ln in links
                       if ln.joint is not None and ln.joint_type != "fixed"}
        self.joint_names = [self.links[n].joint for n in order
                            if self.links[n].joint_type != "fixed" and self.links[n].joint]

    def children(self, name):
        """Names of the links whose parent is ``name``."""
        return [n for n in self.order if self.links[n].parent == name]

    def velocity_limits(self):
        """Joint name -> velocity limit, for joints that state one."""
        return {ln.joint: ln.velocity_limit for ln in self.links.values()
                if ln.joint in self.joints and ln.velocity_limit}

    def forward(self, q, qd=None, qdd=None):
        """World-frame pose, velocity and acceleration of every link's frame.

        Parameters
        ----------
        q, qd, qdd : dict joint name -> float, or -> ndarray (T,) for T times at once
            Joint positions, velocities, accelerations (missing joints are 0).

        Returns
        -------
        dict link name -> FrameState
            Vectors (3,) and rotations (3, 3), or (T, 3) and (T, 3, 3).
        """
        qd = qd or {}
        qdd = qdd or {}
        out = {}
        z = np.zeros(3)
        for name in self.order:
            ln = self.links[name]
            if ln.parent is None:
                out[name] = FrameState(self.base_origin.copy(), ln.R_origin.copy(), z, z, z, z)
                continue
            P = out[ln.parent]
            d = _mv(P.R, ln.origin)
            Rj = P.R @ ln.R_origin
            k = _mv(Rj, ln.axis)
            w, alpha = P.w, P.alpha
            x = q.get(ln.joint, 0.0)
            xd, xdd = _col(qd.get(ln.joint, 0.0)), _col(qdd.get(ln.joint, 0.0))
            lin_v = cross(w, d)
            lin_a = cross(P.alpha, d) + cross(w, cross(w, d))
            if ln.joint_type in ("revolute", "continuous"):
                R = Rj @ _rotation(ln.axis, x)
                w = w + k * xd
                alpha = alpha + k * xdd + cross(P.w, k * xd)
            elif ln.joint_type == "prismatic":
                R = Rj
                d = d + k * _col(x)
                lin_v = cross(P.w, d) + k * xd
                lin_a = (cross(P.alpha, d) + cross(P.w, cross(P.w, d))
                         + 2 * cross(P.w, k * xd) + k * xdd)
            else:
                R = Rj
            out[name] = FrameState(P.p + d, R, P.v + lin_v, w, P.a + lin_a, alpha)
        return out

    def joint_torques(self, states, gravity, loads=None):
        """Inverse dynamics: joint name -> (force, moment about the joint, drive torque).

        The force and moment (world frame, moment about the child frame origin) are what the
        parent applies to the child's subtree; the drive torque (N m, or N for prismatic
        joints) is the moment's (force's) component along the joint axis.

        Newton-Euler over the tree from leaves to root, with the link inertias and the
        external loads ``loads`` (link -> (force, point, torque), world frame), e.g. the
        cable's bracket reactions on the links.  ``states`` and ``loads`` of T times at
        once (``forward`` of arrays, loads (T, 3)) give forces (T, 3) and drives (T,).
        """
        g = np.asarray(gravity, float)
        loads = loads or {}
        F = {}   # net force the parent applies to the subtree of each link
        M = {}   # net moment about the link frame origin, world frame
        for name in reversed(self.order):
            ln = self.links[name]
            st = states[name]
            c = st.p + _mv(st.R, ln.com)
            Iw = st.R @ ln.inertia @ np.swapaxes(st.R, -1, -2)
            a_c = st.a + cross(st.alpha, c - st.p) + cross(st.w, cross(st.w, c - st.p))
            f = ln.mass * (a_c - g)
            m = _mv(Iw, st.alpha) + cross(st.w, _mv(Iw, st.w)) + cross(c - st.p, f)
            if name in loads:
                fe, pe, te = loads[name]
                f = f - fe
                m = m - te - cross(pe - st.p, fe)
            for ch in self.children(name):
                f = f + F[ch]
                m = m + M[ch] + cross(states[ch].p - st.p, F[ch])
            F[name], M[name] = f, m
        out = {}
        for name in self.order:
            ln = self.links[name]
            if ln.parent is None or ln.joint is None:
                continue
            st = states[name]
            k = _mv(states[ln.parent].R @ ln.R_origin, ln.axis)
            along = M[name] if ln.joint_type != "prismatic" else F[name]
            drive = np.einsum("...i,...i->...", k, along)
            out[ln.joint] = (F[name], M[name], float(drive) if np.ndim(drive) == 0 else drive)
        return out


def _mv(A, x):
    """Matrix-vector product of (3, 3) or stacked (T, 3, 3) matrices and vectors."""
    if np.ndim(A) == 2 and np.ndim(x) == 1:
        return A @ x
    return np.einsum("...ij,...j->...i", A, x)


def _col(x):
    """A joint value as a factor of 3-vectors: a float, or (T,) -> (T, 1)."""
    return x if np.ndim(x) == 0 else np.asarray(x, float)[:, None]


def _rotation(axis, angle):
    """Rotation about a unit axis: (3, 3) for a float angle, (T, 3, 3) for (T,) angles."""
    if np.ndim(angle) == 0:
        return axis_angle(axis, angle)
    a = np.asarray(angle, float)
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(a)[:, None, None], np.cos(a)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def forward_many(robot, trajectory, t):
    """``robot.forward`` at the times ``t`` (T,) of ``trajectory`` in one batch (link ->
    FrameState of (T, 3) vectors and (T, 3, 3) rotations, world frame)."""
    P, V, A = trajectory.sample(np.asarray(t, float))
    names = trajectory.names
    return robot.forward({n: P[:, j] for j, n in enumerate(names)},
                         {n: V[:, j] for j, n in enumerate(names)},
                         {n: A[:, j] for j, n in enumerate(names)})


class LinkFrame:
    """A link whose motion is fully prescribed by the trajectory: a moving frame.

    ``offset`` and ``R_offset`` place the attachment frame in the link frame.
    """

    def __init__(self, robot, link, trajectory, offset=None, R_offset=None, cache=None):
        self.robot, self.link, self.trajectory = robot, link, trajectory
        self.offset = np.zeros(3) if offset is None else np.asarray(offset, float)
        self.R_offset = np.eye(3) if R_offset is None else np.asarray(R_offset, float)
        self._cache = cache if cache is not None else KinematicsCache(robot, trajectory)
        self._t, self._state = None, None

    def pose(self, t):
        """Origin and rotation of the attachment frame at ``t``."""
        st = self.state(t)
        return st.p, st.R

    def angular_many(self, t):
        """Rotation (T, 3, 3) and angular velocity (T, 3) of the attachment frame at the
        times ``t`` (T,), world frame, in one batched forward kinematics."""
        st = forward_many(self.robot, self.trajectory, t)[self.link]
        T = len(t)
        return (np.broadcast_to(st.R, (T, 3, 3)) @ self.R_offset,
                np.broadcast_to(st.w, (T, 3)))

    def state(self, t):
        """World-frame state of the attachment frame at ``t``."""
        if t == self._t:
            return self._state
        st = self._cache(t)[self.link]
        d = st.R @ self.offset
        wd = cross(st.w, d)
        out = FrameState(st.p + d, st.R @ self.R_offset, st.v + wd, st.w,
                         st.a + cross(st.alpha, d) + cross(st.w, wd), st.alpha)
        self._t, self._state = t, out
        return out


class KinematicsCache:
    """Forward kinematics at the ``SIZE`` times asked last: Newton asks many times a step,
    and the observers of a block of states (``runs.simulate.BLOCK``, 256) ask at each of its
    times, one recorder after another (the KR16 route: 11 forward passes a state before).
    A trajectory that grows as samples arrive (the live one) keeps only the last time: its
    motion near its end changes with the next sample."""

    SIZE = 1024

    def __init__(self, robot, trajectory):
        self.robot, self.trajectory = robot, trajectory
        self._done = {}
        #: the trajectory is known in advance (sampled at many times at once, ``sample``),
        #: not one that grows with live samples
        self.fixed = isinstance(trajectory, Trajectory)
        self._size = self.SIZE if self.fixed else 1

    def __call__(self, t):
        states = self._done.get(t)
        if states is None:
            q, qd, qdd = self.trajectory(t)
            names = self.trajectory.names
            states = self.robot.forward(dict(zip(names, q)), dict(zip(names, qd)),
                                        dict(zip(names, qdd)))
            if len(self._done) >= self._size:  # dicts keep their order: drop the oldest
                del self._done[next(iter(self._done))]
            self._done[t] = states
        return states
