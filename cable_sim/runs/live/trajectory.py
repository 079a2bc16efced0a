"""Joint motion from samples as they arrive: a C1 cubic Hermite spline through them.

Velocities at the knots are central differences (Catmull-Rom; one-sided at the ends), so
the segment between knots ``k - 1`` and ``k`` is final once knot ``k + 1`` has arrived: the
live simulation steps only through final segments (one sample behind the newest), and
the motion it simulates is the spline through the accepted samples (``knot_velocities``
gives the same velocities for an offline run). After the last knot the last position is
held.
"""

import numpy as np

__all__ = ["LiveTrajectory", "knot_velocities"]

#: Knots kept (only the last few are ever evaluated).
KEEP = 8


def knot_velocities(t, q):
    """Catmull-Rom knot velocities (n, J) of samples ``t`` (n,), ``q`` (n, J)."""
    t = np.asarray(t, float)
    q = np.asarray(q, float)
    v = np.zeros_like(q)
    if len(t) < 2:
        return v
    v[0] = (q[1] - q[0]) / (t[1] - t[0])
    v[-1] = (q[-1] - q[-2]) / (t[-1] - t[-2])
    if len(t) > 2:
        v[1:-1] = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    return v


class LiveTrajectory:
    """Joint positions, velocities, accelerations at any time from the knots so far.

    Parameters
    ----------
    names : list of str
        Joint names (the model's driven joints, in order).
    t0 : float
        Time of the first knot, s.
    q0 : array_like, shape (J,)
        Positions there.
    """

    def __init__(self, names, t0, q0):
        self.names = list(names)
        self.reset(t0, q0)

    def add(self, t, q):
        """Append a knot (its time after the last one)."""
        self.t.append(float(t))
        self.q.append(np.asarray(q, float))
        if len(self.t) > KEEP:
            del self.t[0], self.q[0]

    def reset(self, t, q):
        """Forget the past (after a restart): hold ``q`` from ``t``."""
        self.t, self.q = [float(t)], [np.asarray(q, float)]

    @property
    def final_until(self):
        """The end of the last final segment (the second-last knot), or the only knot."""
        return self.t[-2] if len(self.t) > 1 else self.t[-1]

    def _slope(self, k):
        t, q = self.t, self.q
        if len(t) == 1:
            return np.zeros_like(q[0])
        if k == 0:
            return (q[1] - q[0]) / (t[1] - t[0])
        if k == len(t) - 1:
            return (q[k] - q[k - 1]) / (t[k] - t[k - 1])
        return (q[k + 1] - q[k - 1]) / (t[k + 1] - t[k - 1])

    # --- the compiled loop's view (``cable_sim.solvers.fused``) ---------------------------
    @property
    def cycle_time(self):
        """The end of the motion so far (the last knot): the pose is held after it."""
        return self.t[-1]

    repeat = 1

    @property
    def positions(self):
        """The knots' positions, (K, J)."""
        return np.array(self.q)

    def polynomial(self):
        """The spline so far as piecewise polynomials ``(breaks (K,), coef (6, K - 1, J))``,
        ``q(t) = sum_i coef[i, k] (t - breaks[k])^i`` (the Hermite cubics of ``__call__``
        in ascending powers; a single knot: one constant piece)."""
        ts, J = np.array(self.t), len(self.names)
        if len(ts) == 1:
            coef = np.zeros((6, 1, J))
            coef[0, 0] = self.q[0]
            return np.array([ts[0], ts[0] + 1.0]), coef
        q = np.array(self.q)
        h = np.diff(ts)[:, None]
        m = knot_velocities(ts, q)                 # the slopes of ``_slope``
        p0, p1, m0, m1 = q[:-1], q[1:], m[:-1] * h, m[1:] * h
        coef = np.zeros((6, len(h), J))
        coef[0], coef[1] = p0, m0 / h
        coef[2] = (-3 * p0 - 2 * m0 + 3 * p1 - m1) / h**2
        coef[3] = (2 * p0 + m0 - 2 * p1 + m1) / h**3
        return ts, coef

    def __call__(self, t):
        """Positions, velocities, accelerations at ``t``, each shape (J,)."""
        ts = self.t
        z = np.zeros(len(self.names))
        if t >= ts[-1] or len(ts) == 1:
            return self.q[-1].copy(), z, z
        if t <= ts[0]:
            return self.q[0].copy(), z, z
        k = len(ts) - 2
        while ts[k] > t:
            k -= 1
        h = ts[k + 1] - ts[k]
        s = (t - ts[k]) / h
        p0, p1 = self.q[k], self.q[k + 1]
        m0, m1 = self._slope(k) * h, self._slope(k + 1) * h
        s2, s3 = s * s, s * s * s
        q = (2*s3 - 3*s2 + 1) * p0 + (s3 - 2*s2 + s) * m0 + (-2*s3 + 3*s2) * p1 + (s3 - s2) * m1
        qd = ((6*s2 - 6*s) * p0 + (3*s2 - 4*s + 1) * m0 + (-6*s2 + 6*s) * p1
              + (3*s2 - 2*s) * m1) / h
        qdd = ((12*s - 6) * p0 + (6*s - 4) * m0 + (-12*s + 6) * p1 + (6*s - 2) * m1) / h**2
        return q, qd, qdd
