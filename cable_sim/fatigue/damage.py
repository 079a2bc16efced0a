"""Palmgren-Miner linear damage accumulation and life in repeats.

Each counted cycle ``i`` with count ``n_i`` (1 or 1/2) and life ``N_i`` from an S-N
or strain-life curve does damage ``n_i / N_i``; failure is predicted when the sum
reaches 1 (Palmgren 1924, Miner 1945). A motion sequence repeated with damage ``D``
per repeat lasts ``1 / D`` repeats, as in Yoon, Park & Yim, J. Mech. Sci. Tech. 22
(2008) 484-489, Table 3. Everything is vectorised over cycles.
"""

import numpy as np

from .mean_stress import equivalent_amplitude
from .rainflow import count_cycles, count_cycles_closed
from .sn import StrainLifeCurve

__all__ = ["cycle_damage", "miner_damage", "life_in_repeats", "damage_rate", "analyse_history"]


def _as_cycles(cycles):
    """Return ``cycles`` as an (n, 3) float array ``[range, mean, count]``."""
    c = np.asarray(cycles, dtype=np.float64)
    if c.size == 0:
        return c.reshape(0, 3)
    if c.ndim != 2 or c.shape[1] != 3:
        raise ValueError(f"cycles must have shape (n, 3) [range, mean, count], got {c.shape}")
    return c


def cycle_damage(cycles, curve, method="none", **material):
    """Miner damage ``count / N`` of each cycle.

    Parameters
    ----------
    cycles : array_like, shape (n_cycles, 3)
        Rows ``[range, mean, count]`` (from :func:`count_cycles`).
    curve : BasquinCurve or StrainLifeCurve
        For a stress curve the cycles are stresses in Pa, corrected to fully reversed
        amplitudes by ``method`` (see :func:`equivalent_amplitude`). For a
        :class:`StrainLifeCurve` they are strains, ``method`` is one of its
        ``methods`` and the mean stress is taken as ``E`` times the mean strain (the
        cable model is linear elastic).
    method : str, optional
        Mean-stress correction; ``"none"`` ignores the mean.
    **material
        ``Su``, ``Sy``, ``sigma_f``, ``gamma`` as the stress-life method needs them, and
        ``compressive_mean`` (see :func:`equivalent_amplitude`).

    Returns
    -------
    damage : ndarray, shape (n_cycles,)
        ``inf`` for a cycle that fails statically (mean at or beyond the strength).
    """
    c = _as_cycles(cycles)
    amplitude, mean, count = 0.5 * c[:, 0], c[:, 1], c[:, 2]
    if isinstance(curve, StrainLifeCurve):
        if material:
            raise ValueError(
                f"a strain-life curve takes no material keywords, got {sorted(material)}"
            )
        N = curve.cycles_to_failure_strain(amplitude, curve.E * mean, method)
    else:
        N = curve.cycles_to_failure(equivalent_amplitude(amplitude, mean, method, **material))
    N = np.asarray(N, dtype=np.float64)
    # count / N with 1/inf = 0 and count/0 = inf, without warnings.
    damage = np.full(N.shape, np.inf)
    np.divide(count, N, out=damage, where=N > 0)
    return damage


def miner_damage(cycles, curve, method="none", **material):
    """Palmgren-Miner damage sum of a set of cycles; see :func:`cycle_damage`."""
    return float(np.sum(cycle_damage(cycles, curve, method, **material)))


def life_in_repeats(damage_per_repeat):
    """Repeats to failure, ``1 / damage`` (``inf`` for zero damage), vectorised."""
    d = np.asarray(damage_per_repeat, dtype=np.float64)
    if np.isnan(d).any() or (d < 0).any():
        raise ValueError("damage must be >= 0 and not NaN")
    life = np.full(d.shape, np.inf)
    np.divide(1.0, d, out=life, where=d > 0)
    return float(life) if life.ndim == 0 else life


def damage_rate(damage_per_repeat, cycle_time):
    """Damage per second of a sequence repeated every ``cycle_time`` seconds."""
    if not cycle_time > 0:
        raise ValueError(f"cycle_time must be > 0 s, got {cycle_time!r}")
    d = np.asarray(damage_per_repeat, dtype=np.float64) / cycle_time
    return float(d) if d.ndim == 0 else d


def _material_params(material):
    """Mean-stress keywords from a mapping or an object with ``mean_stress_params()``."""
    if material is None:
        return {}
    if hasattr(material, "mean_stress_params"):
        material = material.mean_stress_params()
    # Other entries (E, density, ...) may ride along in a material record.
    return {k: v for k, v in dict(material).items()
            if k in ("Su", "Sy", "sigma_f", "gamma", "compressive_mean")}


def analyse_history(values, curve, methods=("goodman", "gerber", "none"), material=None,
                    closed=True, hysteresis=0.0):
    """Count a history, then damage and life per repeat for several mean-stress methods.

    Parameters
    ----------
    values : array_like, shape (n,)
        One repeat of the history (e.g. maximum principal stress in Pa at one point).
    curve : BasquinCurve or StrainLifeCurve
        Life curve (see :func:`cycle_damage`).
    methods : sequence of str, optional
        Mean-stress corrections to compare (the paper compares Goodman, Gerber, none).
    material : mapping or FatigueMaterial, optional
        ``Su``, ``Sy``, ``sigma_f``, ``gamma``; only those a method needs are used; and
        ``compressive_mean`` (``"tension_only"`` or ``"credit"``).
    closed : bool, optional
        True (default) counts the history as one period of a repeating motion
        (:func:`count_cycles_closed`, all full cycles); False counts it once, residue
        as half cycles (:func:`count_cycles`).
    hysteresis : float, optional
        Gate width in the units of ``values``.

    Returns
    -------
    result : dict
        ``"cycles"``: (n_cycles, 3) array; ``"cycle_damage"``: {method: (n_cycles,)
        array}; ``"damage"``: {method: damage per repeat}; ``"life"``: {method:
        repeats to failure}.
    """
    counter = count_cycles_closed if closed else count_cycles
    cycles = counter(values, hysteresis)
    params = _material_params(material)
    per_cycle, damage, life = {}, {}, {}
    for method in methods:
        if isinstance(curve, StrainLifeCurve):
            d = cycle_damage(cycles, curve, method)
        else:
            d = cycle_damage(cycles, curve, method, **params)
        per_cycle[method] = d
        damage[method] = float(d.sum())
        life[method] = life_in_repeats(damage[method])
    return {"cycles": cycles, "cycle_damage": per_cycle, "damage": damage, "life": life}

