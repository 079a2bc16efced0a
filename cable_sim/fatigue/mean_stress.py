"""Mean-stress corrections: the fully reversed stress amplitude equivalent to a cycle.

A cycle of amplitude ``sigma_a`` about a mean ``sigma_m`` is replaced by the amplitude
``sigma_ar`` of a zero-mean cycle with the same life, which then enters an S-N curve
(:class:`cable_sim.fatigue.sn.BasquinCurve`). With ``sigma_max = sigma_m + sigma_a``:

========== ======================================================= ==================
method     ``sigma_ar``                                            needs
========== ======================================================= ==================
none       ``sigma_a``                                             --
goodman    ``sigma_a / (1 - sigma_m / Su)`` (Goodman 1899)         ``Su``
gerber     ``sigma_a / (1 - (sigma_m / Su)^2)`` (Gerber 1874)      ``Su``
soderberg  ``sigma_a / (1 - sigma_m / Sy)`` (Soderberg 1930)       ``Sy``
morrow     ``sigma_a / (1 - sigma_m / sigma_f')`` (Morrow 1968)    ``sigma_f``
swt        ``sqrt(sigma_max sigma_a)`` (Smith, Watson, Topper 1970) --
walker     ``sigma_max^(1 - gamma) sigma_a^gamma`` (Walker 1970)   ``gamma``
========== ======================================================= ==================

Compressive means (``sigma_m < 0``), for goodman, gerber and soderberg as
``compressive_mean`` says:

* ``"tension_only"`` (default): clipped to zero, no credit taken, ``sigma_ar = sigma_a``
  (the conservative choice; Gerber's parabola as written would *penalise* compression
  like tension, which tests do not show);
* ``"credit"``: the correction carried into compression, so the life is longer than
  without a correction: goodman ``sigma_a / (1 + |sigma_m| / Su)``, gerber
  ``sigma_a / (1 + (sigma_m / Su)^2)`` (the parabola mirrored), soderberg
  ``sigma_a / (1 + |sigma_m| / Sy)``.  Commercial tools' plain Goodman and Gerber do this
  (their "tension only" variants clip); the lives of Yoon, Park & Yim (2008) Table 3
  show it (README, "Table 3 as the paper computed it").

morrow applies its formula to both signs, so a compressive mean lowers the equivalent
amplitude, whatever ``compressive_mean`` says; swt and walker act through ``sigma_max``
and give zero (no damage) when ``sigma_max <= 0``.
A mean at or beyond the strength in the denominator (``Su``, ``Sy`` or ``sigma_f'``)
is static failure: the equivalent amplitude is ``inf`` (no NaN, no warning), which an
S-N curve turns into zero life.

The formulas are those collected in Dowling, *Mechanical Behavior of Materials*, 4th
ed. (2013), ch. 9, and Dowling, Calhoun & Arcari, *Mean stress effects in stress-life
fatigue and the Walker equation*, Fatigue Fract. Eng. Mater. Struct. 32 (2009) 163-179.
Stresses in Pa.
"""

import numpy as np

from .methods import COMPRESSIVE_MEAN, MEAN_STRESS_METHODS

__all__ = ["METHODS", "equivalent_amplitude"]

#: The method names, in the order the documentation lists them.
METHODS = tuple(MEAN_STRESS_METHODS)


def _divide_or_inf(num, den):
    """``num / den`` where ``den > 0``, ``inf`` elsewhere (strength exhausted)."""
    out = np.full(np.broadcast(num, den).shape, np.inf)
    np.divide(num, den, out=out, where=np.broadcast_to(den > 0, out.shape))
    return out


def equivalent_amplitude(amplitude, mean, method="none", *, Su=None, Sy=None, sigma_f=None,
                         gamma=None, compressive_mean="tension_only"):
    """Fully reversed stress amplitude equivalent to cycles with a mean stress.

    Parameters
    ----------
    amplitude : array_like, shape (...)
        Stress amplitude ``sigma_a = range / 2`` in Pa (>= 0).
    mean : array_like, shape (...)
        Mean stress ``sigma_m`` in Pa, broadcast against ``amplitude``.
    method : {"none", "goodman", "gerber", "soderberg", "morrow", "swt", "walker"}
        Correction; see the module docstring for the formulas and for how each treats
        a compressive mean.
    Su : float, optional
        Ultimate tensile strength in Pa (goodman, gerber).
    Sy : float, optional
        Yield strength in Pa (soderberg).
    sigma_f : float, optional
        Fatigue strength coefficient ``sigma_f'`` in Pa (morrow).
    gamma : float, optional
        Walker exponent, ``0 < gamma <= 1`` (walker; 0.5 is SWT).
    compressive_mean : {"tension_only", "credit"}, optional
        How goodman, gerber and soderberg treat ``sigma_m < 0``: clipped to zero (no
        credit, the default) or the formula carried into compression (a longer life).

    Returns
    -------
    sigma_ar : float or ndarray, shape (...)
        Equivalent amplitude in Pa; ``inf`` for a mean at or beyond the strength,
        0 for swt/walker cycles with ``sigma_max <= 0``.

    Raises
    ------
    ValueError
        For an unknown method or ``compressive_mean``, a missing or non-positive
        parameter, a negative amplitude, or NaN input.
    """
    if method not in METHODS:
        raise ValueError(f"unknown mean-stress method {method!r}; choose from {METHODS}")
    params = {"Su": Su, "Sy": Sy, "sigma_f": sigma_f, "gamma": gamma}
    for need in MEAN_STRESS_METHODS[method]:
        value = params[need]
        if value is None or not value > 0:
            raise ValueError(f"mean-stress method {method!r} needs {need} > 0, got {value!r}")
    if compressive_mean not in COMPRESSIVE_MEAN:
        raise ValueError(f"unknown compressive_mean {compressive_mean!r}; choose from "
                         f"{COMPRESSIVE_MEAN}")
    if method == "walker" and gamma > 1:
        raise ValueError(f"Walker exponent gamma must be in (0, 1], got {gamma!r}")
    sa = np.asarray(amplitude, dtype=np.float64)
    sm = np.asarray(mean, dtype=np.float64)
    if np.isnan(sa).any() or np.isnan(sm).any():
        raise ValueError("amplitude and mean must not be NaN")
    if (sa < 0).any():
        raise ValueError("amplitude must be >= 0")
    sa, sm = np.broadcast_arrays(sa, sm)

    if method == "none":
        out = sa.astype(np.float64, copy=True)
    elif method in ("goodman", "gerber", "soderberg"):
        strength = Sy if method == "soderberg" else Su
        if compressive_mean == "credit":
            ratio = sm / strength
            # Gerber mirrored: 1 - r|r| is 1 + r^2 for a compressive mean
            den = 1.0 - (ratio * np.abs(ratio) if method == "gerber" else ratio)
        else:
            ratio = np.maximum(sm, 0.0) / strength  # compressive mean: no credit taken
            den = 1.0 - (ratio * ratio if method == "gerber" else ratio)
        out = _divide_or_inf(sa, den)
    elif method == "morrow":
        out = _divide_or_inf(sa, 1.0 - sm / sigma_f)
    else:
        s_max = sm + sa
        tension = s_max > 0
        if method == "swt":
            out = np.sqrt(np.where(tension, s_max * sa, 0.0))
        else:
            out = np.where(tension, np.maximum(s_max, 0.0) ** (1.0 - gamma) * sa**gamma, 0.0)
    return float(out) if out.ndim == 0 else out
