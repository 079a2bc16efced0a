"""Damage and life per point and method from the histories of many points (arrays in,
the life table out): what ``cable-sim life`` prints and the batch ranks."""

import numpy as np

from .accumulator import DamageAccumulator
from .damage import analyse_history

__all__ = ["life_table", "cumulative_damage"]


def life_table(t, series, names, curve, methods, material, *, stress_factor=1.0,
               hysteresis=0.0, cycle_time=None, window_end=None, closed=False):
    """Damage per repeat and life of every point for every mean-stress method.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s (every step of the run).
    series : ndarray, shape (n, P)
        The counted quantity (before ``stress_factor``) at every point.
    names : list of str, length P
    curve, methods, material
        The life curve, the mean-stress corrections and their strengths.
    cycle_time : float or None
        One motion cycle, s: the cycle ending at ``window_end`` (default the end of the
        history) is counted closed on itself.  None: the whole history is counted, closed
        if ``closed`` (a repeating motion), else open (residue as half cycles).

    Returns
    -------
    dict with ``life_repeats``, ``damage_per_repeat``, ``damage_rate_per_s`` (each
    ``{name: {method: value}}``), ``cycles`` (``{name: (c, 3)}``), ``critical_point``,
    ``counted_closed``, ``window_s``, ``methods``.

    Raises
    ------
    ValueError
        When the history does not hold the window to count.
    """
    t = np.asarray(t, float)
    series = np.asarray(series, float)
    if cycle_time:
        end = t[-1] if window_end is None else window_end
        if end > t[-1] + 1e-9 or end - cycle_time < t[0] - 1e-9:
            raise ValueError(f"the run ({t[0]:g} to {t[-1]:g} s) does not hold the motion "
                             f"cycle {end - cycle_time:g} to {end:g} s that is counted")
        sel = (t >= end - cycle_time - 1e-9) & (t <= end + 1e-9)
        window = t[sel]
        # a closed cycle must not count its first and last sample twice
        vals = series[sel][:-1] if np.isclose(window[-1] - window[0], cycle_time) else series[sel]
        is_closed, span = True, cycle_time
    else:
        vals = series
        is_closed = bool(closed)
        span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    vals = np.asarray(vals, float) * stress_factor
    life, damage, rate, cycles = {}, {}, {}, {}
    for j, name in enumerate(names):
        res = analyse_history(vals[:, j], curve, methods, material, closed=is_closed,
                              hysteresis=hysteresis)
        life[name] = res["life"]
        damage[name] = res["damage"]
        rate[name] = {m: (d / span if span > 0 else float("nan"))
                      for m, d in res["damage"].items()}
        cycles[name] = res["cycles"]
    worst = min(names, key=lambda n: min(life[n].values()))
    return {"life_repeats": life, "damage_per_repeat": damage, "damage_rate_per_s": rate,
            "cycles": cycles, "critical_point": worst, "counted_closed": is_closed,
            "window_s": span, "methods": list(methods)}


def cumulative_damage(series, curve, method, material, *, stress_factor=1.0, hysteresis=0.0,
                      max_updates=1000):
    """Miner damage accumulated since the start at every sample, shape (n, P).

    The scaled history is counted as it would be live (``DamageAccumulator``): cycles
    closed so far plus the open residue as half cycles, updated every ``n / max_updates``
    samples (at a block's last row) and held in between, so a row never shows damage of
    samples that come after it.
    """
    vals = np.asarray(series, float) * stress_factor
    n, P = vals.shape
    acc = DamageAccumulator(P, curve, [method], material, hysteresis)
    out = np.zeros((n, P))
    block = max(1, -(-n // max_updates))
    held = np.zeros(P)
    for start in range(0, n, block):
        stop = min(n, start + block)
        acc.push(vals[start:stop])
        out[start: stop - 1] = held
        held = acc.damage()[method]
        out[stop - 1] = held
    return out
