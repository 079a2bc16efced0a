"""Counting cable states into fatigue damage, with the guard that keeps a diverged model
out of it.

Each state's strain tensors at the points of interest come from the element's strain
operator; stresses and the counted quantity from ``cable_sim.mechanics.strain``, for a
block of states at once (one batched evaluation; the rainflow count does not depend on
the blocks). A state whose strain is not finite, or beyond ``STRAIN_GUARD``, is a diverged
model: it and the states after it in the block are not counted.
"""

import numpy as np

from cable_sim.fatigue.accumulator import DamageAccumulator
from cable_sim.mechanics.strain import counted_quantities, stress_from_strain
from cable_sim.runs.life import make_curve, material
from cable_sim.runs.live.shape import point_arrays

__all__ = ["STRAIN_GUARD", "StateCounter"]

#: Largest |axial Green-Lagrange strain| a state may have (1 is a 73 % stretch): beyond it,
#: or non-finite, the state is a diverged model, never damage.
STRAIN_GUARD = 1.0


class StateCounter:
    """Damage of the points of interest from cable states as the model steps.

    Parameters
    ----------
    element : cable_sim.mechanics.elements.base.Element
        The cable's mesh.
    points : list of cable_sim.mechanics.strain.Point
    fatigue : cable_sim.scene.sections.FatigueSpec
    """

    def __init__(self, element, points, fatigue):
        self.element, self.fat = element, fatigue
        self.n_points = len(points)
        self._strain = element.strain_operator(*point_arrays(points))
        self.damage = self.fresh()

    def fresh(self):
        """A new, empty accumulator for these points and this curve."""
        fat = self.fat
        return DamageAccumulator(self.n_points, make_curve(fat), fat.methods, material(fat),
                                 fat.hysteresis)

    def count(self, qs):
        """Count the cable states ``qs`` (K, n_cable).

        Returns
        -------
        n : int
            States counted (the first ``n``; the others are not fit to count).
        why : str
            Why not all were counted, or ``""``.
        last : dict or None
            ``strain`` (axial), ``stress`` (axial, Pa), ``counted`` (scaled) per point of
            the last counted state.
        """
        el = self.element
        eps = np.stack([self._strain(el.element_vectors(q)) for q in qs])
        qty = counted_quantities(eps, stress_from_strain(eps, el.material))
        counted = qty[self.fat.quantity] * self.fat.stress_factor
        axial = qty["axial_strain"]
        fit = (np.all(np.isfinite(counted), axis=1) & np.all(np.isfinite(axial), axis=1)
               & np.all(np.abs(axial) < STRAIN_GUARD, axis=1))
        n = len(fit) if fit.all() else int(np.argmin(fit))
        why = ""
        if n:
            try:
                self.damage.push(counted[:n])
            except ValueError as exc:
                n, why = 0, f"not counted: {exc}"
        if n < len(fit) and not why:
            why = (f"strain at the points is {axial[n].max():.3g} (not finite or beyond "
                   f"{STRAIN_GUARD:g}): the model diverged; not counted")
        last = None
        if n:
            last = {"strain": axial[n - 1].copy(), "stress": qty["axial_stress"][n - 1].copy(),
                    "counted": counted[n - 1].copy()}
        return n, why, last
