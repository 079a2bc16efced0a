"""Joint limits that live samples must respect before they reach the model.

Position limits come from the robot description (URDF ``<limit lower upper>`` of revolute
and prismatic joints), velocity limits from the URDF ``<limit velocity>`` or a scene
link's ``velocity_limit``, an acceleration limit from the caller (robot descriptions
carry none). Every joint also has an absolute bound, ``ABSOLUTE_POSITION``: no joint of a
robot carrying a harness is 10 000 rad (1600 turns) or 10 km from zero, so a value like
1e300 is an encoding error whatever the description says; likewise a joint without a
velocity limit is held to ``ABSOLUTE_VELOCITY``.

Velocities and accelerations are finite differences of consecutive samples on their
filtered times; the sampled motion's differences lie within the limits, but timing noise
of a few percent does not, so a sample is rejected only beyond ``MARGIN`` times a limit.
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["ABSOLUTE_POSITION", "ABSOLUTE_VELOCITY", "MARGIN", "JointLimits"]

ABSOLUTE_POSITION = 1e4
#: Velocity bound of a joint whose description states none (rad/s or m/s): no joint that
#: carries a harness turns at 100 rad/s (950 rpm).
ABSOLUTE_VELOCITY = 100.0
#: Factor on velocity and acceleration limits before a difference counts as a violation.
MARGIN = 1.25
#: Slack on position limits (rad or m): encoders settle a little past a soft limit.
POSITION_SLACK = 1e-3


@dataclass(frozen=True)
class JointLimits:
    """Limits of the driven joints, in the order of the model's joints.

    Attributes
    ----------
    names : tuple of str
    lower, upper : ndarray, shape (J,)
        Position limits, rad or m (``-inf`` / ``inf`` where none is given).
    velocity : ndarray, shape (J,)
        Velocity limits (``ABSOLUTE_VELOCITY`` where none).
    acceleration : ndarray, shape (J,)
        Acceleration limits (``inf`` where none).
    """

    names: tuple
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def of_robot(cls, robot, joints, acceleration_limit=0.0):
        """The limits of ``joints`` of a ``cable_sim.mechanics.robot.Robot``.

        ``acceleration_limit`` (rad/s^2 or m/s^2, 0 for none) applies to every joint.
        """
        links = [robot.links[robot.joints[j]] for j in joints]

        lower = np.array([-np.inf if ln.lower is None else float(ln.lower) for ln in links])
        upper = np.array([np.inf if ln.upper is None else float(ln.upper) for ln in links])
        vel = np.array([float(ln.velocity_limit) if ln.velocity_limit else ABSOLUTE_VELOCITY
                        for ln in links])
        acc = np.full(len(links), float(acceleration_limit) if acceleration_limit > 0
                      else np.inf)
        return cls(tuple(joints), lower, upper, vel, acc)

    def position_violation(self, q):
        """A message naming the first joint out of its position limits, or ``""``."""
        bad = ((q < self.lower - POSITION_SLACK) | (q > self.upper + POSITION_SLACK)
               | (np.abs(q) > ABSOLUTE_POSITION))
        if not bad.any():
            return ""
        j = int(np.argmax(bad))
        lo, hi = max(self.lower[j], -ABSOLUTE_POSITION), min(self.upper[j], ABSOLUTE_POSITION)
        return f"joint {self.names[j]} at {q[j]:.6g} is outside [{lo:.6g}, {hi:.6g}]"

    def motion_violation(self, dq_dt, d2q_dt2):
        """``(kind, message)`` for a velocity or acceleration beyond ``MARGIN`` times its
        limit, or ``("", "")``; ``d2q_dt2`` may be None (no previous velocity)."""
        over = np.abs(dq_dt) > MARGIN * self.velocity
        if over.any():
            j = int(np.argmax(over))
            return "velocity_limit", (f"joint {self.names[j]} moves at {abs(dq_dt[j]):.4g} "
                                      f"(limit {self.velocity[j]:g}) since the last sample")
        if d2q_dt2 is not None:
            over = np.abs(d2q_dt2) > MARGIN * self.acceleration
            if over.any():
                j = int(np.argmax(over))
                return "acceleration_limit", (
                    f"joint {self.names[j]} accelerates at {abs(d2q_dt2[j]):.4g} (limit "
                    f"{self.acceleration[j]:g}) since the last sample")
        return "", ""
