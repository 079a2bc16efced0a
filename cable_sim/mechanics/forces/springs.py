"""Retraction springs: a force along the line from a link point to a cable point.

The cable point ``x_b = X_b q[cols_b]`` (a material point at arc length s) and the link point
``x_a = X_a q[cols_a] + f_a(t)`` (a prescribed frame's point has no columns) are affine in the
coordinates.  With ``d = x_b - x_a``, length ``l = |d|``, ``u = d / l`` the spring pulls the
cable point towards the link with the tension

    T(l) = preload + k (l - l_free)              (law "linear"; "constant": T = preload)
         + k_stop (l - l_max) for l > l_max,  - k_stop (l_min - l) for l < l_min
         + c u . (x_b' - x_a')                    (viscous damping along the spring),

so the force on the cable is ``f = -T u`` (and ``+T u`` on a body anchor).  Its Jacobians
(``K = -dQ/dq``, ``C = -dQ/dv``) are exact: ``df/dd = -(T_l u u^T + (T / l) P)
- c u w^T P / l`` with ``P = I - u u^T`` and ``w`` the relative velocity, and
``df/dw = -c u u^T``.
"""

import numpy as np

from cable_sim.io.errors import SolverError

_I3 = np.eye(3)


class RetractionSpring:
    """A spring between an anchor point and a cable material point (see the module docstring).

    Parameters
    ----------
    anchor_point : (cols, X, f)
        The link point as ``Anchor.point`` gives it.
    cable_cols, cable_X : ndarray
        The cable point's columns and its (3, len) map.
    law : {"linear", "constant"}
    stiffness, preload, free_length, min_length, max_length, stop_stiffness, damping : float
        SI units; a zero length limit is no limit.
    """

    def __init__(self, name, anchor_point, cable_cols, cable_X, law="linear", stiffness=0.0,
                 preload=0.0, free_length=0.0, min_length=0.0, max_length=0.0,
                 stop_stiffness=1e5, damping=0.0, link=None):
        self.name, self.link = name, link
        self.cols_a, self.X_a, self.f_a = anchor_point
        self.cols_b, self.X_b = np.asarray(cable_cols, int), np.asarray(cable_X, float)
        self.law = law
        self.k = stiffness if law == "linear" else 0.0
        self.preload, self.free_length = preload, free_length
        self.min_length, self.max_length = min_length, max_length
        self.k_stop, self.c = stop_stiffness, damping
        #: multiplies the force (the mounting continuation ramps it from 0 to 1)
        self.scale = 1.0
        self.cols = np.concatenate([self.cols_a, self.cols_b]).astype(int)
        self._Xfull = np.hstack([-self.X_a, self.X_b])      # d = Xfull q[cols] + offset

    def _relative(self, q, v, t):
        d = self.X_b @ q[self.cols_b]
        w = self.X_b @ v[self.cols_b] if v is not None else np.zeros(3)
        if len(self.cols_a):
            d = d - self.X_a @ q[self.cols_a]
            if v is not None:
                w = w - self.X_a @ v[self.cols_a]
        if self.f_a is not None:
            p, pd, _ = self.f_a(t)
            d = d - p
            w = w - pd
        return d, w

    def tension(self, length, rate=0.0):
        """Tension (N) and its derivative dT/dl at a length (m) and lengthening rate (m/s)."""
        T = self.preload + self.k * (length - self.free_length)
        dT = self.k
        if self.max_length and length > self.max_length:
            T += self.k_stop * (length - self.max_length)
            dT += self.k_stop
        if self.min_length and length < self.min_length:
            T -= self.k_stop * (self.min_length - length)
            dT += self.k_stop
        return T + self.c * rate, dT

    def state(self, q, v, t):
        """Length (m), tension (N) and lengthening rate (m/s) at the state."""
        _, _, length, _, rate = self._line(q, v, t)
        return length, self.tension(length, rate)[0], rate

    def link_load(self, q, v, t):
        """The force on the cable point (world, N) and the link point's position: the link
        feels the opposite force there."""
        d, _, _, u, _, T, _ = self._force(q, v, t)
        return -T * u, self.X_b @ q[self.cols_b] - d

    def _line(self, q, v, t):
        """The spring's vector d (world), its rate w, length, direction u and rate u.w."""
        d, w = self._relative(q, v, t)
        length = float(np.linalg.norm(d))
        if not length > 1e-12:  # its line of action is undefined (or the state not finite)
            raise SolverError(f"spring {self.name!r}: its two points coincide (length "
                              f"{length:.3g} m at t = {t:.6g} s)")
        u = d / length
        return d, w, length, u, float(u @ w)

    def _force(self, q, v, t):
        d, w, length, u, rate = self._line(q, v, t)
        T, dT = self.tension(length, rate)
        return d, w, length, u, rate, T * self.scale, dT * self.scale

    def forces(self, q, v, t):
        """Generalized force (n,) on the model's coordinates."""
        _, _, _, u, _, T, _ = self._force(q, v, t)
        Q = np.zeros(len(q))
        np.add.at(Q, self.cols, self._Xfull.T @ (-T * u))
        return Q

    def jacobians(self, q, v, t):
        """``(Q, rows, cols, K, C)``: force and ``-dQ/dq``, ``-dQ/dv`` as COO values."""
        _, w, length, u, rate, T, dT = self._force(q, v, t)
        P = _I3 - np.outer(u, u)
        c = self.c * self.scale
        dfdd = -(dT * np.outer(u, u) + (T / length) * P)
        if c:
            dfdd -= c * np.outer(u, P @ w) / length
        dfdw = -c * np.outer(u, u)
        Q = np.zeros(len(q))
        np.add.at(Q, self.cols, self._Xfull.T @ (-T * u))
        Xf = self._Xfull
        K = -(Xf.T @ dfdd @ Xf)
        C = -(Xf.T @ dfdw @ Xf)
        k = len(self.cols)
        rows = np.repeat(self.cols, k)
        cols = np.tile(self.cols, k)
        return Q, rows, cols, K.ravel(), C.ravel()
