"""The mean-stress methods and the material parameters each needs: the one table of them.

Plain data (no numerics), so the scene loader checks a scene's ``fatigue.methods`` against
it before anything is simulated; ``mean_stress.py`` implements the formulas.
"""

#: method -> names of the ``[fatigue]`` parameters it needs (> 0), in formula order.
MEAN_STRESS_METHODS = {
    "none": (),
    "goodman": ("Su",),
    "gerber": ("Su",),
    "soderberg": ("Sy",),
    "morrow": ("sigma_f",),
    "swt": (),
    "walker": ("gamma",),
}

#: Every parameter some method needs.
STRENGTH_KEYS = ("Su", "Sy", "sigma_f", "gamma")

#: ``fatigue.compressive_mean``: how the methods below treat a compressive mean.
#: ``tension_only``: clipped to zero, no credit (the conservative default); ``credit``: the
#: formula carried into compression, so a compressive mean lengthens the life (Goodman's
#: and Soderberg's lines as written, Gerber's parabola mirrored: ``1 + (sigma_m / Su)^2``),
#: the convention of commercial tools' plain "Goodman" and "Gerber" (their "tension only"
#: variants are the default here) and the one Yoon, Park & Yim's Table 3 shows.
COMPRESSIVE_MEAN = ("tension_only", "credit")

#: The methods ``fatigue.compressive_mean`` applies to (morrow always takes both signs;
#: swt and walker act through sigma_max).
COMPRESSIVE_MEAN_METHODS = ("goodman", "gerber", "soderberg")


def material_parameters(source, methods):
    """The parameters ``methods`` need, read from ``source`` (attributes), as a dict; with
    ``compressive_mean`` (when ``source`` has it and a method it applies to is listed)."""
    names = {n for m in methods for n in MEAN_STRESS_METHODS[m]}
    out = {n: getattr(source, n) for n in STRENGTH_KEYS if n in names}
    if hasattr(source, "compressive_mean") and set(methods) & set(COMPRESSIVE_MEAN_METHODS):
        out["compressive_mean"] = source.compressive_mean
    return out
