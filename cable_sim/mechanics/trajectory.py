"""Joint trajectories: waypoints, C2 interpolation, repetition, validation.

Interpolation (stated end conditions):

* ``quintic`` (default): one quintic polynomial per waypoint interval matching position,
  velocity and acceleration at both ends.  Velocities at waypoints are the given ones, or
  zero (rest-to-rest moves, what a robot's point-to-point program does); accelerations at
  waypoints are zero.  The result is C2, and a cycle that starts and ends at rest repeats
  seamlessly.
* ``cubic``: ``scipy.interpolate.CubicSpline`` through the samples (C2): ``"periodic"``
  when the trajectory repeats (first and last samples must then be equal), else the end
  velocities given with the samples, or zero (``"clamped"``) without them.
* ``auto`` (the scene's default): ``quintic`` for sparse waypoints (samples at least
  ``DENSE_INTERVAL`` apart, a point-to-point program), ``cubic`` for dense samples (a
  recording: a rest-to-rest move between every 10 ms sample would stop the arm at each).

A trajectory repeats as a cycle ``repeat`` times; life prediction counts in repeats.
"""

import math
from dataclasses import dataclass

import numpy as np

from cable_sim.io.errors import InputError


#: Median sample interval (s) below which ``auto`` interpolates with a cubic spline through
#: the samples (a recording) instead of rest-to-rest quintic moves (waypoints).
DENSE_INTERVAL = 0.1


def resolve_interpolation(interpolation, t):
    """``quintic`` or ``cubic`` for the samples at times ``t`` (``auto`` picks by spacing)."""
    if interpolation != "auto":
        return interpolation
    t = np.asarray(t, float)
    return "cubic" if len(t) > 2 and float(np.median(np.diff(t))) < DENSE_INTERVAL else "quintic"


def describe(traj, source):
    """One line saying what a trajectory is and how it is interpolated and repeated."""
    how = {"quintic": ("rest-to-rest quintic moves between waypoints" if traj.velocities is None
                       else "quintic moves through the given velocities"),
           "cubic": "a cubic spline through the samples (C2)"}[traj.interpolation]
    rep = (f"repeated {traj.repeat} times (trajectory.repeat; the last repeat is counted)"
           if traj.repeat > 1 else "run once (trajectory.repeat = 1)")
    return (f"{source}: {len(traj.t)} samples over {traj.cycle_time:g} s, {how}, {rep}; "
            f"life in repeats of this {traj.cycle_time:g} s cycle")


class TrajectoryError(InputError):
    """A bad trajectory; the message names the sample and the joint."""


def validate_samples(t, names, positions, velocities=None, *, known_joints=None,
                     required_joints=None, velocity_limits=None, source="trajectory"):
    """Check waypoint arrays; raises TrajectoryError naming the sample (index, time) and joint.

    Parameters
    ----------
    t : ndarray, shape (n,)
    names : list of str, length J
    positions : ndarray, shape (n, J), rad or m
    velocities : ndarray, shape (n, J), optional
    known_joints : collection of str, optional
        Joint names the robot has.
    required_joints : collection of str, optional
        Joints that must be present (the driven ones).
    velocity_limits : dict name -> float, optional
        Max |joint velocity|; a jump between samples faster than the limit is an error.
    """
    t = np.asarray(t, float)
    P = np.asarray(positions, float)
    if t.ndim != 1 or len(t) < 2:
        raise TrajectoryError(f"{source}: needs at least 2 samples, got {t.size}")
    if P.shape != (len(t), len(names)):
        raise TrajectoryError(f"{source}: positions have shape {P.shape}, expected "
                              f"({len(t)}, {len(names)})")
    if len(set(names)) != len(names):
        raise TrajectoryError(f"{source}: duplicate joint names {names}")
    if known_joints is not None:
        for nm in names:
            if nm not in known_joints:
                raise TrajectoryError(f"{source}: unknown joint {nm!r} (the robot has "
                                      f"{', '.join(sorted(known_joints))})")
    if required_joints is not None:
        missing = [j for j in required_joints if j not in names]
        if missing:
            raise TrajectoryError(f"{source}: joints missing: {', '.join(missing)}")
    bad_t = np.where(~np.isfinite(t))[0]
    if bad_t.size:
        raise TrajectoryError(f"{source}: sample {bad_t[0]} has a non-finite time")
    for arr, what in ((P, "position"), (velocities, "velocity")):
        if arr is None:
            continue
        arr = np.asarray(arr, float)
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            i, j = bad[0]
            raise TrajectoryError(f"{source}: sample {i} (t={t[i]:g} s) has a non-finite "
                                  f"{what} for joint {names[j]!r}")
    dt = np.diff(t)
    bad = np.where(dt <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        raise TrajectoryError(f"{source}: time is not increasing at sample {i} "
                              f"(t={t[i]:g} s after {t[i - 1]:g} s)")
    if velocity_limits:
        rate = np.abs(np.diff(P, axis=0)) / dt[:, None]
        for j, nm in enumerate(names):
            lim = velocity_limits.get(nm)
            if lim is None:
                continue
            over = np.where(rate[:, j] > lim * (1 + 1e-9))[0]
            if over.size:
                i = over[0] + 1
                raise TrajectoryError(
                    f"{source}: joint {nm!r} jumps at sample {i} (t={t[i]:g} s): "
                    f"{rate[over[0], j]:.4g} > velocity limit {lim:g}")


def _quintic(p0, v0, a0, p1, v1, a1, T):
    """Coefficients (6, ...) of p(s) on [0, T] matching position, velocity, acceleration."""
    c0, c1, c2 = p0, v0, 0.5 * a0
    d = p1 - (c0 + c1 * T + c2 * T**2)
    e = v1 - (c1 + 2 * c2 * T)
    f = a1 - 2 * c2
    c3 = (10 * d - 4 * e * T + 0.5 * f * T**2) / T**3
    c4 = (-15 * d + 7 * e * T - f * T**2) / T**4
    c5 = (6 * d - 3 * e * T + 0.5 * f * T**2) / T**5
    return np.stack(np.broadcast_arrays(c0, c1, c2, c3, c4, c5))


@dataclass
class Trajectory:
    """Interpolated joint motion ``q(t)`` with derivatives, repeating ``repeat`` times.

    Times are shifted so the cycle starts at 0; after the last repeat the final
    waypoint is held.
    """

    names: list
    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray = None
    interpolation: str = "quintic"
    repeat: int = 1
    source: str = "trajectory"
    #: joints the scene's motion does not drive, held at these values (their columns are
    #: constant), joint name -> value
    held: dict = None

    def __post_init__(self):
        self.t = np.asarray(self.t, float) - float(self.t[0])
        self.positions = np.asarray(self.positions, float)
        self.cycle_time = float(self.t[-1])
        if self.interpolation == "auto":
            self.interpolation = resolve_interpolation("auto", self.t)
        if self.repeat > 1:
            span = np.ptp(self.positions, axis=0)
            gap = np.abs(self.positions[-1] - self.positions[0])
            bad = np.where(gap > 1e-6 * np.maximum(span, 1.0))[0]
            if bad.size:
                j = int(bad[0])
                raise TrajectoryError(
                    f"{self.source}: repeats {self.repeat} times (trajectory.repeat) but does "
                    f"not end where it starts: joint {self.names[j]!r} starts at "
                    f"{self.positions[0, j]:.6g} and ends at {self.positions[-1, j]:.6g}; make "
                    "it a closed cycle or set trajectory.repeat = 1")
        if self.interpolation == "quintic":
            V = (np.zeros_like(self.positions) if self.velocities is None
                 else np.asarray(self.velocities, float))
            T = np.diff(self.t)[:, None]
            zero = np.zeros_like(self.positions[:-1])
            self._coef = _quintic(self.positions[:-1], V[:-1], zero, self.positions[1:],
                                  V[1:], zero, T)            # (6, n-1, J)
        elif self.interpolation == "cubic":
            from scipy.interpolate import CubicSpline  # only here: slow to import
            if self.repeat > 1:
                P = self.positions.copy()
                P[-1] = P[0]                     # equal within the check above
                bc = "periodic"
            else:
                P, bc = self.positions, "clamped"
                V = None if self.velocities is None else np.asarray(self.velocities, float)
                if V is not None:
                    bc = ((1, V[0]), (1, V[-1]))
            self._spline = CubicSpline(self.t, P, axis=0, bc_type=bc)
        else:
            raise TrajectoryError(f"unknown interpolation {self.interpolation!r}")

    @property
    def duration(self):
        """Total time of all repeats, s."""
        return self.cycle_time * self.repeat

    def polynomial(self):
        """The motion of one cycle as piecewise polynomials for compiled evaluation:
        ``(breaks (K + 1,), coef (6, K, J))``, ``q(t) = sum_i coef[i, k] (t - breaks[k])^i``
        on ``[breaks[k], breaks[k + 1]]`` (ascending powers; a cubic's top two are zero)."""
        if self.interpolation == "quintic":
            return self.t.copy(), np.ascontiguousarray(self._coef)
        c = self._spline.c[::-1]                               # scipy: descending powers
        coef = np.zeros((6,) + c.shape[1:])
        coef[: c.shape[0]] = c
        return np.asarray(self._spline.x, float).copy(), coef

    def __call__(self, t):
        """Joint positions, velocities and accelerations at ``t``, each shape (J,)."""
        tc = self.cycle_time
        if t >= self.duration:
            return self.positions[-1].copy(), np.zeros(len(self.names)), np.zeros(len(self.names))
        t = max(t, 0.0)
        if self.repeat > 1:
            t = math.fmod(t, tc)
        if self.interpolation == "cubic":
            return self._spline(t), self._spline(t, 1), self._spline(t, 2)
        k = min(int(np.searchsorted(self.t, t, side="right")) - 1, len(self.t) - 2)
        s = t - self.t[k]
        c = self._coef[:, k]
        p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        v = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
        a = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
        return p, v, a

    def sample(self, t):
        """``__call__`` at many times: positions, velocities, accelerations, each (T, J)."""
        t = np.asarray(t, float).reshape(-1)
        J = len(self.names)
        P, V, A = np.empty((len(t), J)), np.zeros((len(t), J)), np.zeros((len(t), J))
        after = t >= self.duration
        P[after] = self.positions[-1]
        tt = np.maximum(t[~after], 0.0)
        if self.repeat > 1:
            tt = np.fmod(tt, self.cycle_time)
        if self.interpolation == "cubic":
            P[~after], V[~after] = self._spline(tt), self._spline(tt, 1)
            A[~after] = self._spline(tt, 2)
            return P, V, A
        k = np.minimum(np.searchsorted(self.t, tt, side="right") - 1, len(self.t) - 2)
        s = (tt - self.t[k])[:, None]
        c = self._coef[:, k]                                    # (6, T', J)
        P[~after] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        V[~after] = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
        A[~after] = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
        return P, V, A
