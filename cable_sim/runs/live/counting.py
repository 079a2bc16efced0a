"""Counting cable states into fatigue damage, with the guard that keeps a diverged model
out of it.

The strain, stress and counted quantity at the points of interest come from the offline
runs' evaluator (``cable_sim.mechanics.strain.PointEvaluator``, with the scene's strain
recovery: a supported end's strain from the support's reaction, which needs each state's
multipliers, velocities and time), for a block of states at once (one batched evaluation;
the rainflow count does not depend on the blocks). A state whose strain is not finite, or
beyond ``STRAIN_GUARD``, is a diverged model: it and the states after it in the block are
not counted.
"""

import math

import numpy as np

from cable_sim.fatigue.accumulator import DamageAccumulator
from cable_sim.mechanics.strain import PointEvaluator
from cable_sim.runs.life import make_curve, material, strain_recovery

__all__ = ["STRAIN_GUARD", "StateCounter", "damage_report"]

#: Largest |axial Green-Lagrange strain| a state may have (1 is a 73 % stretch): beyond it,
#: or non-finite, the state is a diverged model, never damage.
STRAIN_GUARD = 1.0


class StateCounter:
    """Damage of the points of interest from the model's states as it steps.

    Parameters
    ----------
    scene : cable_sim.scene.Scene
    sim : cable_sim.runs.build.Simulation
    points : list of cable_sim.mechanics.strain.Point
    """

    def __init__(self, scene, sim, points):
        self.fat = scene.fatigue
        self.n_points = len(points)
        self.evaluator = PointEvaluator(sim.cable, points, strain_recovery(scene), sim.model)
        self.damage = self.fresh()

    def fresh(self):
        """A new, empty accumulator for these points and this curve."""
        fat = self.fat
        return DamageAccumulator(self.n_points, make_curve(fat), fat.methods, material(fat),
                                 fat.hysteresis)

    def count(self, q, lam, v, t, fc=None):
        """Count the states ``q`` (K, n), ``lam`` (K, m), ``v`` (K, n) at times ``t`` (K,)
        (``fc`` (K, model.n_forces): their constraints' forces, when known).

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
        _, _, qty = self.evaluator.evaluate(q, lam, v, t, fc, tensors=False)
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
            why = (f"strain at the points is {np.abs(axial[n]).max():.3g} (not finite or "
                   f"beyond {STRAIN_GUARD:g}): the model diverged; not counted")
        last = None
        if n:
            last = {"strain": axial[n - 1].copy(), "stress": qty["axial_stress"][n - 1].copy(),
                    "counted": counted[n - 1].copy()}
        return n, why, last


def damage_report(dmg, operating_s, idle_s, method, point_names):
    """Damage per method (P,), its rate per operating second, and the predicted and the
    remaining life (s) of the critical point (the largest rate of ``method``)."""
    T = operating_s
    rate = {k: (v / T if T > 0 else np.zeros_like(v)) for k, v in dmg.items()}
    j = int(np.argmax(rate[method])) if len(point_names) else 0
    r = rate[method][j]
    life = 1.0 / r if r > 0 else math.inf
    remaining = max(0.0, 1.0 - dmg[method][j]) / r if r > 0 else math.inf
    return {"damage": dmg, "damage_rate": rate, "method": method,
            "critical_point": point_names[j], "predicted_life_s": life,
            "remaining_life_s": remaining, "operating_time_s": T, "idle_time_s": idle_s,
            "point_names": list(point_names)}
