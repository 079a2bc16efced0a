"""The cable's isotropic material: the one place its relations (Poisson, Lame) are written."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material (St. Venant-Kirchhoff in the elements).

    Parameters
    ----------
    youngs_modulus, shear_modulus : float
        Pa.
    density : float
        kg/m^3.
    """

    youngs_modulus: float
    shear_modulus: float
    density: float

    def __post_init__(self):
        for name in ("youngs_modulus", "shear_modulus", "density"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"material: {name} must be positive and finite, got {value!r}")
        nu = self.poisson
        if not -1.0 < nu < 0.5:
            raise ValueError(f"material: Poisson's ratio E/(2G) - 1 = {nu:.6g} is outside "
                             f"(-1, 0.5) (E = {self.youngs_modulus}, G = {self.shear_modulus})")

    @property
    def poisson(self):
        """Poisson's ratio ``E / (2 G) - 1``: the one place this relation is written."""
        return self.youngs_modulus / (2.0 * self.shear_modulus) - 1.0

    def lame(self):
        """Lame constants ``(lambda, mu)``, Pa: ``lambda = E nu / ((1 + nu)(1 - 2 nu))``,
        ``mu = G``."""
        nu = self.poisson
        lam = self.youngs_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        return lam, self.shear_modulus
