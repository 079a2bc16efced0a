"""Rigid bodies in natural coordinates: the centre of mass and the three body axes.

A body's 12 coordinates are ``(r, u, v, w)``: the centre of mass and the body's unit
axes, all in the world frame (Garcia de Jalon & Bayo, "Kinematic and Dynamic Simulation
of Multibody Systems", 1994).  A material point at body coordinates ``x`` (from the centre
of mass) is at ``r + x_1 u + x_2 v + x_3 w``: linear in the coordinates, so the mass matrix
is constant, ``blockdiag(m I3, Ibar (x) I3)`` with ``Ibar = tr(J)/2 I - J`` the second
moments of mass about the centre of mass, and there are no velocity-dependent inertia forces.
Six orthonormality constraints (``BodyFrame``) leave 6 degrees of freedom; the
parameterisation has no singular orientation (unlike Euler angles) and no normalisation
drift (the constraints are enforced at every step by the index-3 integrator).
"""

import numpy as np


class NaturalBody:
    """A rigid body block of 12 coordinates at ``offset`` in the model's q.

    Parameters
    ----------
    name : str
    mass : float, kg
    inertia : ndarray (3, 3)
        Inertia tensor about the centre of mass in body axes, kg m^2.
    gravity : 3-vector, world, m/s^2
    """

    n = 12

    def __init__(self, name, mass, inertia, gravity=(0.0, 0.0, 0.0), offset=0):
        self.name, self.offset = name, offset
        self.m = float(mass)
        J = np.asarray(inertia, float)
        Ibar = 0.5 * np.trace(J) * np.eye(3) - J
        if self.m <= 0 or np.any(np.linalg.eigvalsh(Ibar) <= 0):
            raise ValueError(f"body {name!r}: mass must be > 0 and the inertia must satisfy "
                             "the triangle inequality (Ixx + Iyy > Izz, ...)")
        self.mass = np.zeros((12, 12))
        self.mass[:3, :3] = self.m * np.eye(3)
        self.mass[3:, 3:] = np.kron(Ibar, np.eye(3))
        self._gravity = np.zeros(12)
        self._gravity[:3] = self.m * np.asarray(gravity, float)

    @staticmethod
    def coordinates(p_com, R):
        """Coordinates of a body with centre of mass ``p_com`` and rotation ``R``."""
        return np.concatenate([p_com, R[:, 0], R[:, 1], R[:, 2]])

    @staticmethod
    def velocities(v_com, w, R):
        """Coordinate velocities from the centre-of-mass velocity and angular velocity."""
        return np.concatenate([v_com, np.cross(w, R[:, 0]), np.cross(w, R[:, 1]),
                               np.cross(w, R[:, 2])])

    def forces(self, q, v, t):
        """Applied forces: gravity only (no gyroscopic terms in natural coordinates)."""
        return self._gravity

    def jacobians(self, q, v, t):
        """Forces and zero Jacobians (gravity is constant)."""
        z = np.zeros((12, 12))
        return self._gravity, z, z

    def rotation(self, qb):
        """Rotation matrix (columns u, v, w) from the body's 12 coordinates."""
        return qb[3:12].reshape(3, 3).T
