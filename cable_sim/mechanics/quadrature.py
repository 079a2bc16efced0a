"""Gauss-Legendre rules on the unit interval and tensor products of them."""

import numpy as np


def gauss_unit(n):
    """Gauss-Legendre points and weights on [0, 1]; exact for polynomials of degree 2n - 1.

    Returns
    -------
    points, weights : ndarray, shape (n,)
    """
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def gauss_centered(n):
    """Gauss-Legendre points and weights on [-1/2, 1/2]; exact for degree 2n - 1."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * x, 0.5 * w


def tensor_rule(n_axial, n_cross):
    """Points (xi, s, t) and weights of a line x square rule.

    xi in [0, 1] along the beam axis, s and t in [-1/2, 1/2] across the section
    (section coordinates y = width * s, z = height * t).

    Returns
    -------
    points : ndarray, shape (n_axial * n_cross**2, 3)
    weights : ndarray, shape (n_axial * n_cross**2,)
        Weights sum to 1 (the unit cell's volume).
    """
    xi, wx = gauss_unit(n_axial)
    if n_cross == 0:
        # Beam axis only: the cross-section integral becomes the section centre value.
        s, ws = np.zeros(1), np.ones(1)
    else:
        s, ws = gauss_centered(n_cross)
    X, S, T = np.meshgrid(xi, s, s, indexing="ij")
    W = wx[:, None, None] * ws[None, :, None] * ws[None, None, :]
    return np.stack([X.ravel(), S.ravel(), T.ravel()], axis=1), W.ravel()
