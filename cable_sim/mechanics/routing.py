"""Routing a cable: material points by arc length as linear maps of the coordinates, hold
frames, the manufactured shape laid out from a hold, and the frames that mount it.

Every ANCF field is a polynomial in the element coordinate xi with coefficients linear in
the nodal vectors, ``v(xi) = sum_I w_I(xi) X_I``: the position ``r`` and, where the element
has them, the gradients ``r_x`` (tangent), ``r_y``, ``r_z`` (section).  ``ElementMaps`` gives
those weights and their exact xi-derivatives (the weights are fitted once per element as
cubics through four samples, exact for every element here: cubic Hermite for ancf_cable
and ancf3243, quadratic for ancf3333), so a hold, a spring or a guide anywhere along the
cable is a linear map ``v = X q[cols]`` with ``X = w (x) I3`` on the element's coordinates.
"""

import math

import numpy as np

from cable_sim.mechanics.frames import FrameState

_Z3 = np.zeros(3)
_SAMPLES = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])
_VANDER_INV = np.linalg.inv(np.vander(_SAMPLES, 4, increasing=True))


def _weights(element, e, xi, vector):
    """Weights (len(xi), k) of nodal vectors giving ``vector`` at (e, xi) on the centre line."""
    xi = np.atleast_1d(np.asarray(xi, float))
    length = np.full(xi.shape, element.lengths[e])
    zero = np.zeros_like(xi)
    if element.kind == "ancf_cable":
        from cable_sim.mechanics.elements.ancf_cable import hermite
        N, dN, _ = hermite(xi, length)
        table = {"r": N, "r_x": dN}
    else:
        import importlib
        mod = importlib.import_module(f"cable_sim.mechanics.elements.{element.kind}")
        N, dN = mod.shape_functions(xi, zero, zero, length)
        table = {"r": N, "r_x": dN[:, :, 0], "r_y": dN[:, :, 1], "r_z": dN[:, :, 2]}
    if vector not in table:
        raise ValueError(f"{element.kind} has no {vector} field")
    return table[vector]


class ElementMaps:
    """Weights of the cable's fields at material points, with exact derivatives along s.

    ``weights(e, xi, vector, d)``: (k,) weights of ``d^d vector / ds^d`` on element ``e``'s
    nodal vectors (s the reference arc length; xi = (s - s_e) / l_e).
    """

    def __init__(self, cable):
        self.cable = cable
        self.element = cable.element
        self._coef = {}

    def _coefficients(self, e, vector):
        key = (e, vector)
        if key not in self._coef:
            W = _weights(self.element, e, _SAMPLES, vector)      # (4, k)
            self._coef[key] = _VANDER_INV @ W                   # (4, k): w = sum_j C_j xi^j
        return self._coef[key]

    def weights(self, e, xi, vector="r", d=0):
        """(k,) weights of the d-th arc-length derivative of ``vector`` at (e, xi)."""
        C = self._coefficients(e, vector)
        l = self.element.lengths[e]
        out = np.zeros(C.shape[1])
        for j in range(d, 4):
            out += C[j] * (math.factorial(j) / math.factorial(j - d)) * xi ** (j - d)
        return out / l ** d

    def cols(self, e):
        """Global coordinates of element ``e`` (its nodal vectors' components)."""
        return self.element.element_dofs[e]

    @staticmethod
    def matrix(w):
        """(3, 3k) map ``v = X q[cols]`` from weights (k,)."""
        return np.kron(w[None, :], np.eye(3))

    def vector(self, q, e, xi, vector="r", d=0):
        """World value of a field (or its s-derivative) at (e, xi), (3,)."""
        w = self.weights(e, xi, vector, d)
        X = q[self.cols(e)].reshape(-1, 3)
        return w @ X


def hold_rotation(tangent, width):
    """Rotation whose columns are the unit tangent, the width (made normal to it) and height."""
    t = np.asarray(tangent, float)
    t = t / np.linalg.norm(t)
    w = np.asarray(width, float)
    w = w - np.dot(w, t) * t
    w = w / np.linalg.norm(w)
    return np.column_stack([t, w, np.cross(t, w)])


def rotation_log(R):
    """Rotation vector (axis times angle, rad) of a rotation matrix."""
    c = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    angle = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    if math.pi - angle < 1e-6:
        # half turn: the axis from the symmetric part
        B = 0.5 * (R + np.eye(3))
        axis = B[np.argmax(np.diag(B))]
        return angle * axis / np.linalg.norm(axis)
    return angle * v / (2.0 * math.sin(angle))


def rotation_exp(v):
    """Rotation matrix of a rotation vector (Rodrigues)."""
    from cable_sim.mechanics.frames import axis_angle
    a = float(np.linalg.norm(v))
    if a < 1e-15:
        return np.eye(3)
    return axis_angle(v / a, a)


def twist_angle(R, axis):
    """Angle of ``R``'s twist about the unit ``axis`` (swing-twist decomposition), rad."""
    v = rotation_log(R)
    # quaternion of R: (cos a/2, sin a/2 n); its twist part about ``axis``
    a = float(np.linalg.norm(v))
    w = math.cos(0.5 * a)
    xyz = (math.sin(0.5 * a) / a) * v if a > 0 else _Z3
    p = float(np.dot(xyz, axis))
    return 2.0 * math.atan2(p, w)


class _MountPath:
    """A frame along a mounting path, ``t`` in [0, 1] (subclasses give ``_at(t)``): the
    pose, and the last state kept (Newton asks for the same ``t`` repeatedly)."""

    _t = _state = None

    def pose(self, t):
        """Origin and rotation at ``t``."""
        st = self.state(t)
        return st.p, st.R

    def state(self, t):
        """The frame at ``t`` in [0, 1]."""
        if t != self._t:
            t = min(max(t, 0.0), 1.0)
            self._state = self._at(t)
            self._t = t
        return self._state


class MountFrame(_MountPath):
    """A frame moved from pose ``(p0, R0)`` to ``(p1, R1)`` as ``t`` goes from 0 to 1: the
    position on the straight line, the rotation on the geodesic (its velocities are zero:
    mounting is a sequence of static states)."""

    def __init__(self, p0, R0, p1, R1):
        self.p0, self.R0 = np.asarray(p0, float), np.asarray(R0, float)
        self.dp = np.asarray(p1, float) - self.p0
        self.w = rotation_log(self.R0.T @ np.asarray(R1, float))

    def _at(self, t):
        return FrameState(self.p0 + t * self.dp, self.R0 @ rotation_exp(t * self.w),
                          _Z3, _Z3, _Z3, _Z3)


def natural_offset(w, length):
    """End position of a rod of ``length`` whose section frame turns uniformly by the rotation
    vector ``w`` (body axes, start frame), from the start, in the start's axes (its tangent
    is the x axis): ``int_0^L exp(s [w / L]x) e_x ds``, closed form (``W^3 = -a^2 W``)."""
    from cable_sim.mechanics.frames import skew
    om = np.asarray(w, float) / length
    a = float(np.linalg.norm(om))
    W = skew(om)
    if a * length < 1e-6:
        M = length * np.eye(3) + 0.5 * length ** 2 * W + length ** 3 / 6.0 * (W @ W)
    else:
        M = (length * np.eye(3) + (1.0 - math.cos(a * length)) / a ** 2 * W
             + (a * length - math.sin(a * length)) / a ** 3 * (W @ W))
    return M[:, 0]


class RelativeMountFrame(_MountPath):
    """A hold's mounting path relative to the previous hold along the cable (``parent``):
    the relative rotation vector goes linearly from the manufactured ``w0`` to the route's
    ``w1``, and the relative position follows the uniformly bent rod between them
    (``natural_offset``) plus what that rod does not explain, blended in as ``t^2`` (late,
    when the rod is already bent: a straight rod pushed end-on buckles, a bent one gives).  So the
    cable stays near a state of pure bending and twist while it is mounted, with no
    compression that could buckle it on the way (a straight line between the end poses
    passes through buckled states)."""

    def __init__(self, parent, c0, R0, c1, R1, ds):
        self.parent, self.ds = parent, float(ds)
        self.w0, self.w1 = rotation_log(R0), rotation_log(R1)
        if np.dot(self.w0, self.w1) < 0 and np.linalg.norm(self.w1) > 3.0:
            # the route's relative rotation near a half turn: take the nearer branch
            a = np.linalg.norm(self.w1)
            self.w1 = self.w1 * (1.0 - 2.0 * math.pi / a)
        self.r0 = np.asarray(c0, float) - natural_offset(self.w0, self.ds)
        self.r1 = np.asarray(c1, float) - natural_offset(self.w1, self.ds)

    def _at(self, t):
        pp, PR = self.parent.pose(t)
        w = (1.0 - t) * self.w0 + t * self.w1
        b = t * t          # the rest of the position late: once the rod is bent, not straight
        c = natural_offset(w, self.ds) + (1.0 - b) * self.r0 + b * self.r1
        return FrameState(pp + PR @ c, PR @ rotation_exp(w), _Z3, _Z3, _Z3, _Z3)


def align_shape(shape, s, p, R):
    """The chain shape moved rigidly so that its material point at arc length ``s`` is at
    ``p`` with its section frame (tangent, width, height) ``R``."""
    from dataclasses import replace
    P, T, W, H = shape.frames(np.array([s]))
    Rs = np.column_stack([T[0], W[0], H[0]])
    M = R @ Rs.T
    origin = p + M @ (np.asarray(shape.origin, float) - P[0])
    return replace(shape, origin=tuple(origin), axis=tuple(M @ np.asarray(shape.axis, float)),
                   width_direction=tuple(M @ shape.start_frame()[1]))
