"""Gauss-Legendre rules on the unit interval (along an element's axis); section rules are
``cable_sim.mechanics.section.Section.quadrature``."""

import numpy as np


def gauss_unit(n):
    """Gauss-Legendre points and weights on [0, 1]; exact for polynomials of degree 2n - 1.

    Returns
    -------
    points, weights : ndarray, shape (n,)
    """
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w
