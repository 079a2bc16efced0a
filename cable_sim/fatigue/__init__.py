"""Fatigue: rainflow counting (ASTM E1049-85), S-N and strain-life curves,
mean-stress corrections and Palmgren-Miner damage, for one point's stress history
or many points counted live.

Typical use, life in repeats of a motion sequence at one point::

    from cable_sim.fatigue import BasquinCurve, analyse_history
    curve = BasquinCurve(m=5.0, Sc=100e6, Nc=1e6)          # assumed values
    result = analyse_history(stress, curve, material={"Su": 216e6})
    result["life"]  # {"goodman": ..., "gerber": ..., "none": ...}

Names are imported on first use, so reading the method table (``fatigue.methods``, which the
scene loader checks against) does not load the compiled counters.
"""

import importlib

_WHERE = {
    "analyse_history": "damage", "cycle_damage": "damage", "damage_rate": "damage",
    "life_in_repeats": "damage", "miner_damage": "damage",
    "ANNEALED_OFHC_COPPER": "materials", "FatigueMaterial": "materials",
    "equivalent_amplitude": "mean_stress",
    "MEAN_STRESS_METHODS": "methods",
    "HAVE_NUMBA": "rainflow", "aggregate_cycles": "rainflow", "count_cycles": "rainflow",
    "count_cycles_closed": "rainflow", "find_reversals": "rainflow",
    "StreamingRainflow": "streaming",
    "DamageAccumulator": "accumulator",
    "BasquinCurve": "sn", "StrainLifeCurve": "sn",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        value = getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
