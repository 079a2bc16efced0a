"""The cable's material and cross-section: the one place their relations are written."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """An isotropic St. Venant-Kirchhoff material: ``E``, ``G`` (Pa) and density (kg/m^3)."""

    youngs_modulus: float
    shear_modulus: float
    density: float

    def __post_init__(self):
        if not (self.youngs_modulus > 0 and self.shear_modulus > 0 and self.density > 0):
            raise ValueError("youngs_modulus, shear_modulus and density must be > 0")
        if not -1.0 < self.poisson < 0.5:
            raise ValueError(f"E and G give Poisson's ratio {self.poisson:.3g}, outside "
                             "(-1, 0.5)")

    @property
    def poisson(self):
        """Poisson's ratio ``E / (2 G) - 1``."""
        return self.youngs_modulus / (2.0 * self.shear_modulus) - 1.0

    def lame(self):
        """Lame's constants ``(lambda, mu)``, Pa."""
        nu = self.poisson
        E = self.youngs_modulus
        return E * nu / ((1 + nu) * (1 - 2 * nu)), self.shear_modulus


@dataclass(frozen=True)
class Section:
    """A rectangular cross-section ``width`` (local y) x ``height`` (local z), m."""

    width: float
    height: float
    shape: str = "rectangle"

    def __post_init__(self):
        if not (self.width > 0 and self.height > 0):
            raise ValueError("section width and height must be > 0")

    @property
    def area(self):
        """m^2."""
        return self.width * self.height

    @property
    def Iy(self):
        """Second moment about the width axis, integral of z^2 dA, m^4."""
        return self.width * self.height ** 3 / 12.0

    @property
    def Iz(self):
        """Second moment about the height axis, integral of y^2 dA, m^4."""
        return self.height * self.width ** 3 / 12.0

    @property
    def extent_y(self):
        """Half width: the distance of the side fibres from the centre line, m."""
        return 0.5 * self.width

    @property
    def extent_z(self):
        """Half height: the distance of the top fibre from the centre line, m."""
        return 0.5 * self.height

    def contains(self, y, z, slack=1e-12):
        """True when the section offset (y, z) lies in the section."""
        return abs(y) <= self.extent_y + slack and abs(z) <= self.extent_z + slack
