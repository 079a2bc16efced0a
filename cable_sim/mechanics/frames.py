"""Frames whose motion is a prescribed function of time (world-frame kinematics).

A frame's state at time ``t`` is its origin ``p`` and rotation ``R`` (columns: the frame's
axes in the world frame) with linear and angular velocity and acceleration, all in the
world frame.  Clamps and bracket joints attach the cable to such frames; a robot link
whose motion is fully prescribed by its drives is one (it carries no coordinates).
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FrameState:
    """Pose, velocity and acceleration of a frame, world frame, SI units."""

    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    alpha: np.ndarray


def cross(a, b):
    """Cross product of 3-vectors or stacks of them (last axis), without np.cross's overhead."""
    if np.ndim(a) == 1 and np.ndim(b) == 1:
        return _cross3(a, b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _cross3(a, b):
    """Cross product of two 3-vectors in scalar arithmetic (hot path)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def skew(u):
    """Cross-product matrix ``[u]x`` of a 3-vector."""
    x, y, z = float(u[0]), float(u[1]), float(u[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axis_angle(axis, angle):
    """Rotation matrix about a unit axis by ``angle`` radians (Rodrigues)."""
    # Scalar arithmetic: this runs once per time step of a live stepper, where numpy's
    # per-call overhead on 3x3 arrays would dominate.
    x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


ZERO3 = np.zeros(3)


class FixedFrame:
    """A frame at rest (the ground, or a fixed bracket)."""

    def __init__(self, p=ZERO3, R=None):
        self._state = FrameState(np.asarray(p, float), np.eye(3) if R is None else np.asarray(R, float),
                                 ZERO3, ZERO3, ZERO3, ZERO3)

    def state(self, t):
        """The constant state."""
        return self._state

    def pose(self, t):
        """Origin and rotation (constant)."""
        return self._state.p, self._state.R


class SwingProfile:
    """``theta(t) = A * 64 s^3 (1 - s)^3``, ``s = (t - t0) / T``: out to A and back, C2 at ends."""

    def __init__(self, amplitude, duration, start=0.0):
        self.A, self.T, self.t0 = float(amplitude), float(duration), float(start)

    def __call__(self, t):
        """Angle, rate and acceleration at ``t``, rad, rad/s, rad/s^2."""
        s = (t - self.t0) / self.T
        if s <= 0.0 or s >= 1.0:
            return 0.0, 0.0, 0.0
        u = 1.0 - s
        k = 64.0 * self.A
        return (k * s**3 * u**3, k * (3 * s**2 * u**3 - 3 * s**3 * u**2) / self.T,
                k * (6 * s * u**3 - 18 * s**2 * u**2 + 6 * s**3 * u) / self.T**2)


class SpinProfile:
    """Spin-up to a constant ``rate`` over ``ramp`` seconds with a C2 (quintic) rate ramp."""

    def __init__(self, rate, ramp):
        self.rate, self.ramp = float(rate), float(ramp)

    def __call__(self, t):
        """Angle, rate and acceleration at ``t``."""
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if self.ramp <= 0.0 or t >= self.ramp:
            # angle accumulated over the ramp: integral of the smoothstep is ramp / 2
            return self.rate * (t - 0.5 * self.ramp), self.rate, 0.0
        s = t / self.ramp
        h = 6 * s**5 - 15 * s**4 + 10 * s**3
        H = self.ramp * (s**6 - 3 * s**5 + 2.5 * s**4)
        dh = (30 * s**4 - 60 * s**3 + 30 * s**2) / self.ramp
        return self.rate * H, self.rate * h, self.rate * dh


class RotatingFrame:
    """A frame turning about a fixed world axis through ``pivot`` by ``profile(t)``.

    ``p0, R0`` give the frame's pose at angle zero, world frame.
    """

    def __init__(self, pivot, axis, profile, p0=ZERO3, R0=None):
        self.pivot = np.asarray(pivot, float)
        axis = np.asarray(axis, float)
        self.axis = axis / np.linalg.norm(axis)
        self.profile = profile
        self.p0 = np.asarray(p0, float)
        self.R0 = np.eye(3) if R0 is None else np.asarray(R0, float)
        self._arm = self.p0 - self.pivot
        self._cache_t, self._cache = None, None
        self._pose_t, self._pose = None, None

    def state(self, t):
        """Pose and derivatives at ``t`` (the last one is cached: Newton asks repeatedly)."""
        if t == self._cache_t:
            return self._cache
        self._cache_t, self._cache = t, self._state(t)
        return self._cache

    def pose(self, t):
        """Origin and rotation only (what position constraints need each Newton step)."""
        if t == self._pose_t:
            return self._pose
        Rz = axis_angle(self.axis, self.profile(t)[0])
        self._pose_t, self._pose = t, (self.pivot + Rz @ self._arm, Rz @ self.R0)
        return self._pose

    def angular_many(self, t):
        """Rotation (T, 3, 3) and angular velocity (T, 3) at the times ``t`` (T,), world
        frame: the profile time by time, Rodrigues' formula batched."""
        th, dth = np.array([self.profile(float(x))[:2] for x in np.asarray(t)]).reshape(-1, 2).T
        x, y, z = self.axis
        c, s = np.cos(th), np.sin(th)
        C = 1.0 - c
        Rz = np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s,
                       y * x * C + z * s, c + y * y * C, y * z * C - x * s,
                       z * x * C - y * s, z * y * C + x * s, c + z * z * C],
                      axis=-1).reshape(-1, 3, 3)
        return Rz @ self.R0, dth[:, None] * self.axis

    def _state(self, t):
        th, dth, ddth = self.profile(t)
        Rz = axis_angle(self.axis, th)
        w = dth * self.axis
        alpha = ddth * self.axis
        d = Rz @ self._arm
        wd = _cross3(w, d)
        return FrameState(self.pivot + d, Rz @ self.R0, wd, w,
                          _cross3(alpha, d) + _cross3(w, wd), alpha)
