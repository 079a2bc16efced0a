"""Shapes for the 3-D view: the cable as a tube of capsules, rings, pointers, rotations.

The tube is one capsule per centre-line segment (Rerun's ``Capsules3D``: a cylinder with
hemispherical caps, from its origin along its local +z): consecutive capsules share their
end spheres, so the tube has no seams at any bend, and each segment carries its own colour.
All functions are vectorised over frames; shapes are in the docstrings.
"""

from __future__ import annotations

import numpy as np

__all__ = ["quaternions_z_to", "ring_points", "rotation_quaternions", "tube_capsules", "unit"]


def unit(v: np.ndarray, fallback=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``v / |v|`` along the last axis; ``fallback`` where ``|v| = 0``."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 0, v / np.where(n > 0, n, 1.0), np.asarray(fallback, dtype=float))


def quaternions_z_to(d: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of the shortest rotations taking +z to the unit vectors ``d``.

    Parameters
    ----------
    d : numpy.ndarray
        Unit vectors, shape ``(..., 3)``.

    Returns
    -------
    numpy.ndarray
        Shape ``(..., 4)``; a half turn about x where ``d`` is -z.
    """
    d = np.asarray(d, dtype=float)
    # q = (z x d, 1 + z . d), normalised: z x d = (-d_y, d_x, 0)
    q = np.stack([-d[..., 1], d[..., 0], np.zeros(d.shape[:-1]), 1.0 + d[..., 2]], axis=-1)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    flip = n[..., 0] < 1e-9
    q = np.where(flip[..., None], np.array([1.0, 0.0, 0.0, 0.0]), q / np.where(n > 1e-9, n, 1.0))
    return q


def rotation_quaternions(R: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotation matrices ``R``, shape ``(..., 3, 3)`` -> ``(..., 4)``.

    Shepperd's method: the largest of ``w, x, y, z`` is found first, so no division is ill
    conditioned.
    """
    R = np.asarray(R, dtype=float)
    m = R.reshape(-1, 3, 3)
    tr = np.trace(m, axis1=1, axis2=2)
    cand = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    k = np.argmax(cand, axis=1)
    q = np.empty((len(m), 4))
    for case in range(4):
        s = k == case
        if not np.any(s):
            continue
        a = m[s]
        if case == 0:
            r = np.sqrt(1.0 + tr[s]) * 2
            q[s] = np.stack([(a[:, 2, 1] - a[:, 1, 2]) / r, (a[:, 0, 2] - a[:, 2, 0]) / r,
                             (a[:, 1, 0] - a[:, 0, 1]) / r, 0.25 * r], axis=1)
        elif case == 1:
            r = np.sqrt(1.0 + a[:, 0, 0] - a[:, 1, 1] - a[:, 2, 2]) * 2
            q[s] = np.stack([0.25 * r, (a[:, 0, 1] + a[:, 1, 0]) / r, (a[:, 0, 2] + a[:, 2, 0]) / r,
                             (a[:, 2, 1] - a[:, 1, 2]) / r], axis=1)
        elif case == 2:
            r = np.sqrt(1.0 + a[:, 1, 1] - a[:, 0, 0] - a[:, 2, 2]) * 2
            q[s] = np.stack([(a[:, 0, 1] + a[:, 1, 0]) / r, 0.25 * r, (a[:, 1, 2] + a[:, 2, 1]) / r,
                             (a[:, 0, 2] - a[:, 2, 0]) / r], axis=1)
        else:
            r = np.sqrt(1.0 + a[:, 2, 2] - a[:, 0, 0] - a[:, 1, 1]) * 2
            q[s] = np.stack([(a[:, 0, 2] + a[:, 2, 0]) / r, (a[:, 1, 2] + a[:, 2, 1]) / r, 0.25 * r,
                             (a[:, 1, 0] - a[:, 0, 1]) / r], axis=1)
    return q.reshape(R.shape[:-2] + (4,))


def tube_capsules(points: np.ndarray, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Capsules along polylines, one a segment.

    Parameters
    ----------
    points : numpy.ndarray
        Polyline points, shape ``(n, k, 3)``.
    keep : numpy.ndarray, optional
        Which of the ``k - 1`` segments to draw (bool, shape ``(k - 1,)``); all by default.

    Returns
    -------
    translations, quaternions, lengths : numpy.ndarray
        Shapes ``(n, m, 3)``, ``(n, m, 4)`` and ``(n, m)`` for the ``m`` kept segments: each
        capsule starts at its segment's first point and runs along it.
    """
    p = np.asarray(points, dtype=float)
    start, end = p[:, :-1], p[:, 1:]
    if keep is not None:
        start, end = start[:, keep], end[:, keep]
    d = end - start
    length = np.linalg.norm(d, axis=-1)
    return start, quaternions_z_to(unit(d)), length


def ring_points(centre: np.ndarray, axis: np.ndarray, radius: float, count: int = 40) -> np.ndarray:
    """A closed circle of ``count + 1`` points around ``axis`` through ``centre``.

    Parameters
    ----------
    centre, axis : numpy.ndarray
        Shapes ``(n, 3)``: the circle's centres and normals, one a frame.
    radius : float
        Its radius.
    count : int, optional
        Points on the circle (the first is repeated at the end).

    Returns
    -------
    numpy.ndarray
        Shape ``(n, count + 1, 3)``.
    """
    a = unit(axis)
    helper = np.where(np.abs(a[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = unit(np.cross(a, helper))
    e2 = np.cross(a, e1)
    phi = np.linspace(0.0, 2 * np.pi, count + 1)
    return (centre[:, None] + radius * (np.cos(phi)[None, :, None] * e1[:, None]
                                        + np.sin(phi)[None, :, None] * e2[:, None]))
