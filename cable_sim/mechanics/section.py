"""Beam cross-sections shared by the elements.

``Section`` is a rectangle, a circle (solid round cable) or an annulus (tube, jacketed
cable), in local section coordinates ``(y, z)`` centred on the centroid: ``y`` along the
width, ``z`` along the height.  Besides the section constants it provides quadrature rules
that are *exact* for polynomials in ``(y, z)`` up to a requested total degree, which is what
an ANCF element with a position field polynomial in ``y, z`` needs to integrate its mass and
stiffness over a round section (a tensor rule on a bounding square is not exact on a disk).

Quadrature rules (``Section.quadrature(degree)``), stated with their degree argument:

* rectangle: tensor Gauss-Legendre with ``n = ceil((d + 1) / 2)`` points per direction.
  It integrates ``y^a z^b`` exactly for ``a, b <= 2n - 1``, hence every monomial of total
  degree ``<= 2n - 1``; that is ``d`` for odd ``d`` and ``d + 1`` for even ``d`` (so the rule
  for an even request is one degree better than asked: ``exact_degree`` reports it).
* circle and annulus: polar product rule.  In polar coordinates
  ``y^a z^b dA = r^(a+b+1) cos^a(t) sin^b(t) dr dt``.  The angular factor is a
  trigonometric polynomial of degree ``a + b <= d``; ``M = d + 1`` equally spaced angles
  integrate every trigonometric polynomial of degree ``<= M - 1 = d`` exactly over a period.
  Odd ``a + b`` then integrates to exactly zero, so only even ``k = a + b`` survives and the
  radial factor ``r^(k+1)`` has degree ``<= d + 1`` (d even) or ``<= d`` (d odd);
  ``n = floor(d / 2) + 1`` Gauss-Legendre points in ``r`` on ``[r_i, r_o]`` (degree
  ``2n - 1``) integrate it exactly, the Jacobian ``r`` being folded into the weights.  The
  rule has ``(floor(d/2) + 1) (d + 1)`` points and is tight: ``y^(d+1)`` contains
  ``cos((d+1) t)``, which ``d + 1`` equally spaced angles (one of them at ``t = 0``) do not
  integrate to zero.  For ``d <= 1`` the rule is the single centroid point instead (exact to
  degree 1 by central symmetry; ``exact_degree`` reports 1).
* Every section here is centrally symmetric about its centroid (the origin), so odd
  monomials integrate to zero and a rule through the centroid alone is exact to degree 1:
  the elements use that for their on-axis (Poisson) integrals.
"""

from dataclasses import dataclass

import numpy as np

SHAPES = ("rectangle", "circle", "annulus")


@dataclass(frozen=True)
class Section:
    """A beam cross-section in local coordinates (y along the width, z along the height).

    Parameters
    ----------
    shape : {"rectangle", "circle", "annulus"}
    width, height : float
        Rectangle sizes along y and z, m.
    diameter : float
        Circle or annulus outer diameter, m.
    inner_diameter : float
        Annulus inner diameter, m (``0 < inner_diameter < diameter``).
    """

    shape: str
    width: float = 0.0
    height: float = 0.0
    diameter: float = 0.0
    inner_diameter: float = 0.0

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"unknown section shape {self.shape!r}; expected one of {SHAPES}")
        sizes = {"rectangle": ("width", "height"), "circle": ("diameter",),
                 "annulus": ("diameter", "inner_diameter")}[self.shape]
        for name in sizes:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{self.shape} section: {name} must be positive and finite, "
                                 f"got {value!r}")
        if self.shape == "annulus" and self.inner_diameter >= self.diameter:
            raise ValueError(f"annulus section: inner_diameter ({self.inner_diameter}) must be "
                             f"smaller than diameter ({self.diameter})")

    # --- section constants ------------------------------------------------------------
    @property
    def area(self):
        """Section area, m^2."""
        if self.shape == "rectangle":
            return self.width * self.height
        return 0.25 * np.pi * (self.diameter**2 - self._di**2)

    @property
    def Iy(self):
        """Second moment ``integral z^2 dA`` (bending about the y axis), m^4."""
        if self.shape == "rectangle":
            return self.width * self.height**3 / 12.0
        return np.pi * (self.diameter**4 - self._di**4) / 64.0

    @property
    def Iz(self):
        """Second moment ``integral y^2 dA`` (bending about the z axis), m^4."""
        if self.shape == "rectangle":
            return self.height * self.width**3 / 12.0
        return self.Iy

    @property
    def Ip(self):
        """Polar moment ``Iy + Iz``, m^4 (the torsion stiffness of a warping-free section)."""
        return self.Iy + self.Iz

    @property
    def J(self):
        """Saint-Venant torsion constant, m^4.

        ``pi d^4 / 32`` (circle), ``pi (d^4 - d_i^4) / 32`` (annulus); for a rectangle with
        long side ``b`` and short side ``t`` the classical series (Timoshenko & Goodier)
        ``J = b t^3 / 3 [1 - 192 t / (pi^5 b) sum_{n odd} tanh(n pi b / (2 t)) / n^5]``,
        summed until the terms are below round-off (they fall off as n^-5).
        """
        if self.shape != "rectangle":
            return np.pi * (self.diameter**4 - self._di**4) / 32.0
        b, t = max(self.width, self.height), min(self.width, self.height)
        n = np.arange(1, 400, 2, dtype=float)   # n^-5 < 1e-13 beyond n = 400
        series = np.sum(np.tanh(n * np.pi * b / (2.0 * t)) / n**5)
        return b * t**3 / 3.0 * (1.0 - 192.0 * t / (np.pi**5 * b) * series)

    @property
    def extent_y(self):
        """Half size along y (distance of the "side" fibre), m."""
        return 0.5 * (self.width if self.shape == "rectangle" else self.diameter)

    @property
    def extent_z(self):
        """Half size along z (distance of the "top" fibre), m."""
        return 0.5 * (self.height if self.shape == "rectangle" else self.diameter)

    @property
    def _di(self):
        return self.inner_diameter if self.shape == "annulus" else 0.0

    # --- quadrature -------------------------------------------------------------------
    def exact_degree(self, degree):
        """Total polynomial degree that ``quadrature(degree)`` actually integrates exactly."""
        d = _check_degree(degree)
        if self.shape == "rectangle":
            return 2 * _gauss_count(d) - 1
        return max(d, 1)

    def quadrature(self, degree):
        """Points and weights over the section, exact for total degree ``<= degree``.

        Parameters
        ----------
        degree : int
            Required total polynomial degree in (y, z), >= 0.

        Returns
        -------
        y, z, w : ndarray, shape (g,)
            Points in m and weights in m^2 with ``sum(w) = area``; see the module docstring
            for the rules and their exactness.
        """
        d = _check_degree(degree)
        if d <= 1 and self.shape != "rectangle":
            # The centroid: exact to degree 1 since the section is centrally symmetric (the
            # polar rule would put its single point off-centre).
            return np.zeros(1), np.zeros(1), np.full(1, self.area)
        if self.shape == "rectangle":
            x, wx = np.polynomial.legendre.leggauss(_gauss_count(d))
            Y, Z = np.meshgrid(0.5 * self.width * x, 0.5 * self.height * x, indexing="ij")
            W = np.outer(wx, wx) * (0.25 * self.area)
            return Y.ravel(), Z.ravel(), W.ravel()
        ro, ri = 0.5 * self.diameter, 0.5 * self._di
        x, wx = np.polynomial.legendre.leggauss(d // 2 + 1)
        r = 0.5 * (ro + ri) + 0.5 * (ro - ri) * x
        wr = 0.5 * (ro - ri) * wx * r                     # r dr: the polar Jacobian folded in
        m = d + 1
        t = 2.0 * np.pi * np.arange(m) / m
        R, T = np.meshgrid(r, t, indexing="ij")
        W = np.outer(wr, np.full(m, 2.0 * np.pi / m))
        return (R * np.cos(T)).ravel(), (R * np.sin(T)).ravel(), W.ravel()

    def surface_point(self, angle):
        """The outer fibre at ``angle`` around the section (rad, from the top +z towards +y),
        as section offsets ``(y, z)``, m."""
        dy, dz = np.sin(angle), np.cos(angle)
        if abs(dy) < 1e-15:
            dy = 0.0
        if abs(dz) < 1e-15:
            dz = 0.0
        if self.shape == "rectangle":
            t = min(self.extent_y / abs(dy) if dy else np.inf,
                    self.extent_z / abs(dz) if dz else np.inf)
        else:
            t = 0.5 * self.diameter
        return float(t * dy), float(t * dz)

    def contains(self, y, z, tol=1e-12):
        """True where the point (y, z) lies in the closed section (relative tolerance tol)."""
        y, z = np.asarray(y, float), np.asarray(z, float)
        if self.shape == "rectangle":
            return ((np.abs(y) <= self.extent_y * (1 + tol))
                    & (np.abs(z) <= self.extent_z * (1 + tol)))
        r2 = y * y + z * z
        ro, ri = 0.5 * self.diameter, 0.5 * self._di
        return (r2 <= (ro * (1 + tol)) ** 2) & (r2 >= (ri * (1 - tol)) ** 2)


def _check_degree(degree):
    d = int(degree)
    if d != degree or d < 0:
        raise ValueError(f"quadrature degree must be a non-negative integer, got {degree!r}")
    return d


def _gauss_count(d):
    """Gauss-Legendre points per direction for total degree d: 2n - 1 >= d."""
    return (d + 2) // 2
